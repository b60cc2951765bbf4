// The C++ smoke test: the header compiles as C++ (C++11 and later, -pedantic), its
// types and functions are usable from C++ code, and a two-joint mesh skins right.
#include "skinning.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <type_traits>

static_assert(sizeof(skinning_joint_matrix) == 64 && alignof(skinning_joint_matrix) == 64,
              "the kernel's palette element");
static_assert(sizeof(skinning_dual_quat) == 32 && alignof(skinning_dual_quat) == 16,
              "the DQS palette element");
static_assert(std::is_same<skinning_status, int32_t>::value, "statuses are int32_t");
static_assert(std::is_trivially_copyable<skinning_influences>::value, "influences copy");

namespace {

// What an engine's wrapper might look like: the status as an exception-free result.
struct Result {
    skinning_status status;
    skinning_error_info info;
    explicit operator bool() const { return status == SKINNING_OK; }
};

}  // namespace

int main() {
    // Joint 1 is lifted by one unit; vertex 1 is half on each joint, vertex 2 on joint 1.
    skinning_joint_matrix palette[2] = {};
    for (int j = 0; j < 2; j++)
        for (int r = 0; r < 3; r++) palette[j].rows[r][r] = 1.0f;
    palette[1].rows[1][3] = 1.0f;

    const float x[3] = {0.0f, 1.0f, 2.0f}, y[3] = {0.0f, 0.0f, 0.0f}, z[3] = {0.0f, 0.0f, 0.0f};
    const uint8_t j0[3] = {0, 0, 1}, j1[3] = {0, 1, 1};
    const float w0[3] = {1.0f, 0.5f, 1.0f}, w1[3] = {0.0f, 0.5f, 0.0f};

    skinning_influences_desc desc;
    std::memset(&desc, 0, sizeof desc);
    desc.joint_type = SKINNING_JOINT_U8;
    desc.weight_type = SKINNING_WEIGHT_F32;
    desc.slots = 2;
    desc.vertex_count = 3;
    desc.joint_count = 2;
    desc.joints[0] = j0;
    desc.joints[1] = j1;
    desc.weights[0] = w0;
    desc.weights[1] = w1;
    skinning_influences influences;
    Result r;
    r.status = skinning_influences_init(&influences, &desc, &r.info);
    if (!r) {
        std::fprintf(stderr, "init: %s\n", r.info.message);
        return 1;
    }
    skinning_influences copy = influences;  // plain data: copies are fine

    skinning_input in;
    std::memset(&in, 0, sizeof in);
    in.positions.x = x;
    in.positions.y = y;
    in.positions.z = z;
    in.positions.len = 3;
    float ox[3], oy[3], oz[3];
    skinning_aabb box = skinning_aabb_empty();
    skinning_output out;
    std::memset(&out, 0, sizeof out);
    out.positions.x = ox;
    out.positions.y = oy;
    out.positions.z = oz;
    out.positions.len = 3;
    out.bounds = &box;
    r.status = skinning_skin_lbs(palette, 2, &copy, &in, &out, SKINNING_BACKEND_AUTO, 0, &r.info);
    if (!r || oy[0] != 0.0f || oy[1] != 0.5f || oy[2] != 1.0f || box.max[1] != 1.0f) {
        std::fprintf(stderr, "skin: %s (%g %g %g)\n", skinning_error_message(r.status), oy[0],
                     oy[1], oy[2]);
        return 1;
    }
    // An error from C++: the palette is too short.
    r.status = skinning_skin_lbs(palette, 1, &copy, &in, &out, SKINNING_BACKEND_AUTO, 0, &r.info);
    if (r.status != SKINNING_ERROR_PALETTE_TOO_SHORT) return 1;
    std::printf("C++ smoke (libskinning %s, %s): skinned y = %g %g %g, box max y %g; "
                "short palette: %s\n",
                skinning_version(), skinning_backend_name(skinning_backend_detect()), oy[0], oy[1],
                oy[2], box.max[1], r.info.message);
    return 0;
}
