// A C entry point to ozz-animation's SkinningJob over raw pointers, and the SIMD path
// ozz's headers picked. Part of the skinning crate's benchmark (MIT OR Apache-2.0);
// ozz itself comes from $OZZ_DIR and is not copied here.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ozz/base/maths/simd_math.h"
#include "ozz/geometry/runtime/skinning_job.h"

extern "C" {

// Positions and normals are AoS float3 (12-byte stride); per vertex `influences` joint
// indices and `influences - 1` weights (ozz restores the last). `normals` / `out_normals`
// may be null. `matrices` are `joints` column-major 4x4 float matrices, 16-byte aligned.
// Returns SkinningJob::Run's result (false: the job did not validate).
bool ozz_skin(int vertex_count, int influences, const float* matrices, size_t joints,
              const uint16_t* indices, const float* weights, const float* positions,
              const float* normals, float* out_positions, float* out_normals) {
  const size_t n = static_cast<size_t>(vertex_count);
  const size_t k = static_cast<size_t>(influences);
  ozz::geometry::SkinningJob job;
  job.vertex_count = vertex_count;
  job.influences_count = influences;
  job.joint_matrices = ozz::span<const ozz::math::Float4x4>(
      reinterpret_cast<const ozz::math::Float4x4*>(matrices), joints);
  job.joint_indices = ozz::span<const uint16_t>(indices, n * k);
  job.joint_indices_stride = sizeof(uint16_t) * k;
  if (k > 1) {
    job.joint_weights = ozz::span<const float>(weights, n * (k - 1));
    job.joint_weights_stride = sizeof(float) * (k - 1);
  }
  job.in_positions = ozz::span<const float>(positions, n * 3);
  job.in_positions_stride = sizeof(float) * 3;
  job.out_positions = ozz::span<float>(out_positions, n * 3);
  job.out_positions_stride = sizeof(float) * 3;
  if (normals != nullptr) {
    job.in_normals = ozz::span<const float>(normals, n * 3);
    job.in_normals_stride = sizeof(float) * 3;
    job.out_normals = ozz::span<float>(out_normals, n * 3);
    job.out_normals_stride = sizeof(float) * 3;
  }
  return job.Run();
}

// The OZZ_SIMD_* macros ozz's simd_math_config.h defined in this build.
const char* ozz_simd_path() {
  static const std::string path = [] {
    std::string s;
    auto add = [&s](const char* m) { s += s.empty() ? m : std::string(" ") + m; };
#ifdef OZZ_SIMD_AVX2
    add("OZZ_SIMD_AVX2");
#endif
#ifdef OZZ_SIMD_AVX
    add("OZZ_SIMD_AVX");
#endif
#ifdef OZZ_SIMD_FMA
    add("OZZ_SIMD_FMA");
#endif
#ifdef OZZ_SIMD_SSE4_2
    add("OZZ_SIMD_SSE4_2");
#endif
#ifdef OZZ_SIMD_SSE4_1
    add("OZZ_SIMD_SSE4_1");
#endif
#ifdef OZZ_SIMD_SSE2
    add("OZZ_SIMD_SSE2");
#endif
#ifdef OZZ_SIMD_SSEx
    add("OZZ_SIMD_SSEx");
#endif
#ifdef OZZ_SIMD_REF
    add("OZZ_SIMD_REF");
#endif
#ifdef __AVX512F__
    add("(compiler: __AVX512F__, unused by ozz)");
#endif
    return s;
  }();
  return path.c_str();
}
}
