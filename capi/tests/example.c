/* The README's example: a two-joint arm, its palette from a glTF-style skeleton
 * (4×4 column-major matrices), three vertices skinned with LBS and with DQS.
 * .ci/capi compiles and runs it, so the README cannot drift from the API. */
#include "skinning.h"

#include <stdio.h>

static int check(skinning_status st, const skinning_error_info *info) {
    if (st != SKINNING_OK) fprintf(stderr, "%s: %s\n", skinning_error_message(st), info->message);
    return st == SKINNING_OK;
}

int main(void) {
    /* Joint 0 at the origin, joint 1 (its child) at (0, 1, 0), bent 90 degrees about z. */
    const uint16_t parents[2] = {SKINNING_NO_PARENT, 0};
    const float inverse_binds[2][16] = {
        {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1},
        {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -1, 0, 1}, /* the inverse of "up by 1" */
    };
    const float locals[2][16] = {
        {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1},
        {0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1}, /* rotate z 90°, up by 1 */
    };
    float world[2][16];
    skinning_joint_matrix palette[2];
    skinning_dual_quat dual_quats[2];
    skinning_matrices ib = {&inverse_binds[0][0], 2, SKINNING_LAYOUT_COLUMNS_4X4};
    skinning_matrices lc = {&locals[0][0], 2, SKINNING_LAYOUT_COLUMNS_4X4};
    skinning_matrices_mut wd = {&world[0][0], 2, SKINNING_LAYOUT_COLUMNS_4X4};
    skinning_error_info info;

    /* Three vertices up the arm: on joint 0, half and half, on joint 1. */
    const float x[3] = {0, 0, 0}, y[3] = {0.5f, 1, 2}, z[3] = {0, 0, 0};
    const uint8_t j0[3] = {0, 0, 1}, j1[3] = {0, 1, 1};
    const float w0[3] = {1, 0.5f, 1}, w1[3] = {0, 0.5f, 0};
    float ox[3], oy[3], oz[3];
    skinning_influences_desc desc = {0};
    skinning_influences influences;
    skinning_input in = {0};
    skinning_output out = {0};
    skinning_aabb box;

    /* Once per frame: the palette (and, for DQS, its dual quaternions). */
    if (!check(skinning_palette_compute(parents, 2, ib, lc, NULL, wd, palette, 2, &info), &info))
        return 1;
    if (!check(skinning_dual_quats_from_matrices(palette, 2, dual_quats, 2, &info), &info))
        return 1;

    /* Once per mesh: the influences, validated into storage the caller owns. */
    desc.joint_type = SKINNING_JOINT_U8;
    desc.weight_type = SKINNING_WEIGHT_F32;
    desc.slots = 2;
    desc.vertex_count = 3;
    desc.joint_count = 2;
    desc.joints[0] = j0;
    desc.joints[1] = j1;
    desc.weights[0] = w0;
    desc.weights[1] = w1;
    if (!check(skinning_influences_init(&influences, &desc, &info), &info)) return 1;

    /* Every frame: skin (positions only here; normals and tangents are more planes). */
    in.positions = (skinning_vec3_planes){x, y, z, 3};
    out.positions = (skinning_vec3_planes_mut){ox, oy, oz, 3};
    out.bounds = &box;
    if (!check(skinning_skin_lbs(palette, 2, &influences, &in, &out, SKINNING_BACKEND_AUTO, 0,
                                 &info),
               &info))
        return 1;
    /* The tip (0, 2, 0) turned 90 degrees about the elbow (0, 1, 0) lands at (-1, 1, 0). */
    printf("LBS: tip (%g, %g, %g), box (%g, %g, %g)..(%g, %g, %g)\n", ox[2], oy[2], oz[2],
           box.min[0], box.min[1], box.min[2], box.max[0], box.max[1], box.max[2]);
    if (!check(skinning_skin_dqs(dual_quats, 2, &influences, &in, &out, SKINNING_BACKEND_AUTO, 0,
                                 &info),
               &info))
        return 1;
    printf("DQS: elbow vertex (%g, %g, %g) on %s\n", ox[1], oy[1], oz[1],
           skinning_backend_name(skinning_backend_detect()));
    return (ox[2] + 1.0f) * (ox[2] + 1.0f) < 1e-10f && (oy[2] - 1.0f) * (oy[2] - 1.0f) < 1e-10f
               ? 0
               : 1;
}
