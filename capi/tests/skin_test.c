/*
 * The C test of libskinning: skins the golden file's mesh (written by the Rust API,
 * capi/examples/golden.rs) through the C ABI with every joint type, weight type and
 * slot count, LBS and DQS, every stream set, every backend this machine runs, whole
 * and in sub-ranges with bounds, and requires the same bits; four threads skin
 * disjoint ranges of one mesh at once. Then provokes every status code the API can
 * return and checks the details and that nothing was written.
 *
 *   cc -std=c99 -Wall -Wextra -pedantic -Werror -Icapi/include capi/tests/skin_test.c \
 *      target/capi/libskinning.a -lpthread -ldl -lm -o skin_test && ./skin_test golden.bin
 *
 * Exit status 0 when every check passed.
 */
#include "skinning.h"

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond, ...)                                                   \
    do {                                                                   \
        checks++;                                                          \
        if (!(cond)) {                                                     \
            failures++;                                                    \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);           \
            fprintf(stderr, __VA_ARGS__);                                  \
            fputc('\n', stderr);                                           \
        }                                                                  \
    } while (0)

/* ---- the golden file ---------------------------------------------------------- */

typedef struct {
    unsigned char *data;
    size_t len, pos;
} golden;

static uint64_t le(const unsigned char *p, int n) {
    uint64_t v = 0;
    int i;
    for (i = n - 1; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

/* The next record, which must have `tag` and elements of `elem` bytes: a fresh
 * (aligned) copy of its payload, and its element count. */
static void *record(golden *g, const char *tag, size_t elem, size_t *count) {
    const unsigned char *h = g->data + g->pos;
    size_t n, bytes;
    void *out;
    if (g->pos + 16 > g->len || memcmp(h, tag, 4) != 0 || le(h + 4, 4) != elem) {
        fprintf(stderr, "golden file: expected record %s of %zu-byte elements at %zu\n", tag,
                elem, g->pos);
        exit(2);
    }
    n = (size_t)le(h + 8, 8);
    bytes = n * elem;
    if (g->pos + 16 + bytes > g->len) {
        fprintf(stderr, "golden file: record %s is cut short\n", tag);
        exit(2);
    }
    out = malloc(bytes ? bytes : 1);
    if (!out) exit(3);
    memcpy(out, h + 16, bytes);
    g->pos += 16 + bytes;
    if (count) *count = n;
    return out;
}

static int same_bits(const void *a, const void *b, size_t floats) {
    return memcmp(a, b, floats * sizeof(float)) == 0;
}

/* A palette against Rust's rows (12 floats a joint): the same bits in every row, and
   the bottom row the library writes, 0 0 0 1. */
static int same_palette(const skinning_joint_matrix *p, const float *rows, size_t joints) {
    static const float bottom[4] = {0.0f, 0.0f, 0.0f, 1.0f};
    size_t j;
    for (j = 0; j < joints; j++)
        if (!same_bits(p[j].rows, rows + 12 * j, 12) || !same_bits(p[j].bottom, bottom, 4))
            return 0;
    return 1;
}

/* ---- the mesh ------------------------------------------------------------------ */

typedef struct {
    size_t n;
    float *plane[10]; /* px py pz nx ny nz tx ty tz tw */
} mesh;

static skinning_input input_of(const mesh *m, int streams) {
    skinning_input in;
    memset(&in, 0, sizeof in);
    in.positions.x = m->plane[0];
    in.positions.y = m->plane[1];
    in.positions.z = m->plane[2];
    in.positions.len = m->n;
    if (streams >= 2) {
        in.normals.x = m->plane[3];
        in.normals.y = m->plane[4];
        in.normals.z = m->plane[5];
        in.normals.len = m->n;
    }
    if (streams >= 3) {
        in.tangents.x = m->plane[6];
        in.tangents.y = m->plane[7];
        in.tangents.z = m->plane[8];
        in.tangents.w = m->plane[9];
        in.tangents.len = m->n;
    }
    return in;
}

/* Output planes in one buffer of 10 × n floats (pos, nrm, tan), and a box. */
static skinning_output output_of(float *buf, size_t n, int streams, skinning_aabb *box) {
    skinning_output out;
    memset(&out, 0, sizeof out);
    out.positions.x = buf;
    out.positions.y = buf + n;
    out.positions.z = buf + 2 * n;
    out.positions.len = n;
    if (streams >= 2) {
        out.normals.x = buf + 3 * n;
        out.normals.y = buf + 4 * n;
        out.normals.z = buf + 5 * n;
        out.normals.len = n;
    }
    if (streams >= 3) {
        out.tangents.x = buf + 6 * n;
        out.tangents.y = buf + 7 * n;
        out.tangents.z = buf + 8 * n;
        out.tangents.w = buf + 9 * n;
        out.tangents.len = n;
    }
    out.bounds = box;
    return out;
}

static void fill(float *buf, size_t floats) {
    size_t i;
    uint32_t sentinel = 0x7fc0beefu; /* a NaN no skinning call produces */
    for (i = 0; i < floats; i++) memcpy(&buf[i], &sentinel, sizeof sentinel);
}

static int untouched(const float *buf, size_t floats) {
    size_t i;
    uint32_t sentinel = 0x7fc0beefu, v;
    for (i = 0; i < floats; i++) {
        memcpy(&v, &buf[i], sizeof v);
        if (v != sentinel) return 0;
    }
    return 1;
}

/* ---- the palette --------------------------------------------------------------- */

#define MAX_JOINTS 64
static skinning_joint_matrix palette[MAX_JOINTS];
static skinning_joint_matrix palette2[MAX_JOINTS];
static skinning_dual_quat dual[MAX_JOINTS];
static float world[MAX_JOINTS * 16];

typedef struct {
    size_t joints;
    uint16_t *parents;
    float *ib[2], *locals[2], *root[2], *world[2]; /* [rows, columns] */
    float *palette, *dual;
} skeleton;

static void palette_tests(const skeleton *s) {
    int ib, lc, wd;
    skinning_error_info info;
    skinning_status st;
    float cols[MAX_JOINTS * 16];
    size_t j, r, c;
    const skinning_matrix_layout layouts[2] = {SKINNING_LAYOUT_ROWS_3X4,
                                               SKINNING_LAYOUT_COLUMNS_4X4};
    const size_t floats[2] = {12, 16};
    for (ib = 0; ib < 2; ib++)
        for (lc = 0; lc < 2; lc++)
            for (wd = 0; wd < 2; wd++) {
                skinning_matrices ibm, lcm;
                skinning_matrices_mut wdm;
                ibm.data = s->ib[ib];
                ibm.count = s->joints;
                ibm.layout = layouts[ib];
                lcm.data = s->locals[lc];
                lcm.count = s->joints;
                lcm.layout = layouts[lc];
                wdm.data = world;
                wdm.count = s->joints;
                wdm.layout = layouts[wd];
                memset(palette, 0, sizeof palette);
                st = skinning_palette_compute(s->parents, s->joints, ibm, lcm, s->root[lc], wdm,
                                              palette, s->joints, &info);
                CHECK(st == SKINNING_OK, "palette_compute: %s", info.message);
                CHECK(same_palette(palette, s->palette, s->joints),
                      "palette (inverse binds %d, locals %d, world %d) differs from Rust", ib, lc,
                      wd);
                CHECK(same_bits(world, s->world[wd], floats[wd] * s->joints),
                      "world transforms (layout %d) differ from Rust", wd);
            }
    /* The palette in 4×4 columns, converted back into the kernel's rows. */
    for (j = 0; j < s->joints; j++) {
        for (r = 0; r < 3; r++)
            for (c = 0; c < 4; c++) cols[16 * j + 4 * c + r] = s->palette[12 * j + 4 * r + c];
        cols[16 * j + 3] = cols[16 * j + 7] = cols[16 * j + 11] = 0.0f;
        cols[16 * j + 15] = 1.0f;
    }
    {
        skinning_matrices src;
        src.data = cols;
        src.count = s->joints;
        src.layout = SKINNING_LAYOUT_COLUMNS_4X4;
        st = skinning_palette_from_matrices(src, palette2, s->joints, &info);
        CHECK(st == SKINNING_OK && same_palette(palette2, s->palette, s->joints),
              "palette_from_matrices (columns)");
        src.data = s->palette;
        src.layout = SKINNING_LAYOUT_ROWS_3X4;
        st = skinning_palette_from_matrices(src, palette2, s->joints, &info);
        CHECK(st == SKINNING_OK && same_palette(palette2, s->palette, s->joints),
              "palette_from_matrices (rows)");
    }
    st = skinning_dual_quats_from_matrices(palette, s->joints, dual, s->joints, &info);
    CHECK(st == SKINNING_OK, "dual_quats_from_matrices: %s", info.message);
    CHECK(same_bits(dual, s->dual, 8 * s->joints), "dual quaternions differ from Rust");
}

/* ---- skinning cases ------------------------------------------------------------- */

typedef struct {
    uint32_t head[6]; /* joint type, weight type, slots, streams, flags, joint count */
    void *joints[8], *weights[8];
    float *expected[2][3]; /* [lbs, dqs][pos, nrm, tan] */
    float *box[2];
} skin_case;

static skinning_backend backends[8];
static int backend_count = 0;

static int compare_outputs(const float *out, size_t n, const skin_case *c, int method) {
    int streams = (int)c->head[3];
    if (!same_bits(out, c->expected[method][0], 3 * n)) return 0;
    if (streams >= 2 && !same_bits(out + 3 * n, c->expected[method][1], 3 * n)) return 0;
    if (streams >= 3 && !same_bits(out + 6 * n, c->expected[method][2], 4 * n)) return 0;
    return 1;
}

static skinning_status skin_call(int method, const skinning_influences *infl,
                                 const skinning_input *in, const skinning_output *out,
                                 int ranged, size_t first, size_t count,
                                 skinning_backend backend, skinning_flags flags,
                                 size_t joints, skinning_error_info *info) {
    if (method == 0)
        return ranged ? skinning_skin_lbs_range(palette, joints, infl, in, out, first, count,
                                                backend, flags, info)
                      : skinning_skin_lbs(palette, joints, infl, in, out, backend, flags, info);
    return ranged ? skinning_skin_dqs_range(dual, joints, infl, in, out, first, count, backend,
                                            flags, info)
                  : skinning_skin_dqs(dual, joints, infl, in, out, backend, flags, info);
}

static int skin_tests(const mesh *m, const skin_case *c, float *buf, size_t *calls) {
    skinning_influences infl;
    skinning_influences_desc d;
    skinning_error_info info;
    skinning_status st;
    size_t k, n = m->n;
    int method, b, split, ok = 1;
    const size_t splits[2] = {512, 333};
    memset(&d, 0, sizeof d);
    d.joint_type = (skinning_joint_type)c->head[0];
    d.weight_type = (skinning_weight_type)c->head[1];
    d.slots = c->head[2];
    d.vertex_count = n;
    d.joint_count = c->head[5];
    for (k = 0; k < d.slots; k++) {
        d.joints[k] = c->joints[k];
        d.weights[k] = c->weights[k];
    }
    st = skinning_influences_init(&infl, &d, &info);
    CHECK(st == SKINNING_OK, "influences_init: %s", info.message);
    if (st != SKINNING_OK) return 0;
    CHECK(skinning_influences_vertex_count(&infl) == n, "vertex count");
    CHECK(skinning_influences_slots(&infl) == d.slots, "slots");
    CHECK(skinning_influences_palette_len(&infl) <= c->head[5], "palette length");
    for (method = 0; method < 2; method++) {
        int streams = (int)c->head[3];
        skinning_flags flags = c->head[4];
        skinning_input in = input_of(m, streams);
        for (b = 0; b < backend_count; b++) {
            skinning_aabb box, halves[2];
            skinning_output out = output_of(buf, n, streams, &box);
            fill(buf, 10 * n);
            st = skin_call(method, &infl, &in, &out, 0, 0, 0, backends[b], flags, c->head[5],
                           &info);
            (*calls)++;
            CHECK(st == SKINNING_OK, "skin: %s", info.message);
            CHECK(compare_outputs(buf, n, c, method),
                  "case %u/%u/K=%u %s on %s: output differs from Rust", c->head[0], c->head[1],
                  c->head[2], method ? "DQS" : "LBS", skinning_backend_name(backends[b]));
            CHECK(same_bits(&box, c->box[method], 6), "bounds differ from Rust");
            ok &= compare_outputs(buf, n, c, method);
            /* The same mesh in two sub-ranges, each with its own box, merged. */
            for (split = 0; split < 2; split++) {
                size_t at = splits[split];
                skinning_aabb merged;
                fill(buf, 10 * n);
                out.bounds = &halves[0];
                st = skin_call(method, &infl, &in, &out, 1, 0, at, backends[b], flags,
                               c->head[5], &info);
                CHECK(st == SKINNING_OK, "skin range 1: %s", info.message);
                out.bounds = &halves[1];
                st = skin_call(method, &infl, &in, &out, 1, at, n - at, backends[b], flags,
                               c->head[5], &info);
                CHECK(st == SKINNING_OK, "skin range 2: %s", info.message);
                (*calls) += 2;
                merged = skinning_aabb_merge(halves[0], halves[1]);
                CHECK(compare_outputs(buf, n, c, method), "split at %zu differs from Rust", at);
                CHECK(same_bits(&merged, c->box[method], 6), "merged bounds differ from Rust");
                ok &= compare_outputs(buf, n, c, method);
            }
        }
    }
    return ok;
}

/* ---- threads: disjoint sub-ranges of the same buffers at once ------------------------ */

typedef struct {
    const skinning_influences *infl;
    const skinning_input *in;
    const skinning_output *out; /* shared: the same planes for every thread */
    size_t first, count, joints;
    skinning_flags flags;
    skinning_aabb box;
    skinning_status status;
} piece;

static void *skin_piece(void *arg) {
    piece *p = (piece *)arg;
    skinning_output mine = *p->out;
    mine.bounds = &p->box; /* each piece its own box */
    p->status = skinning_skin_lbs_range(palette, p->joints, p->infl, p->in, &mine, p->first,
                                        p->count, SKINNING_BACKEND_AUTO, p->flags, NULL);
    return NULL;
}

static void thread_tests(const mesh *m, const skin_case *c, float *buf) {
    enum { PIECES = 4 };
    skinning_influences infl;
    skinning_influences_desc d;
    skinning_input in = input_of(m, (int)c->head[3]);
    skinning_output out = output_of(buf, m->n, (int)c->head[3], NULL);
    pthread_t threads[PIECES];
    piece pieces[PIECES];
    skinning_aabb merged = skinning_aabb_empty();
    size_t k, n = m->n, chunk = (n / PIECES + 15) / 16 * 16;
    int started = 0;
    memset(&d, 0, sizeof d);
    d.joint_type = (skinning_joint_type)c->head[0];
    d.weight_type = (skinning_weight_type)c->head[1];
    d.slots = c->head[2];
    d.vertex_count = n;
    d.joint_count = c->head[5];
    for (k = 0; k < d.slots; k++) {
        d.joints[k] = c->joints[k];
        d.weights[k] = c->weights[k];
    }
    CHECK(skinning_influences_init(&infl, &d, NULL) == SKINNING_OK, "init");
    fill(buf, 10 * n);
    for (k = 0; k < PIECES; k++) {
        piece *p = &pieces[k];
        p->infl = &infl;
        p->in = &in;
        p->out = &out;
        p->first = k * chunk < n ? k * chunk : n;
        p->count = (k + 1 == PIECES || (k + 1) * chunk > n ? n : (k + 1) * chunk) - p->first;
        p->joints = c->head[5];
        p->flags = c->head[4];
        p->status = -1;
        if (pthread_create(&threads[k], NULL, skin_piece, p) == 0) started++;
    }
    CHECK(started == PIECES, "pthread_create");
    for (k = 0; k < (size_t)started; k++) pthread_join(threads[k], NULL);
    for (k = 0; k < PIECES; k++) {
        CHECK(pieces[k].status == SKINNING_OK, "piece %zu: %s", k,
              skinning_error_message(pieces[k].status));
        merged = skinning_aabb_merge(merged, pieces[k].box);
    }
    CHECK(compare_outputs(buf, n, c, 0), "threaded pieces differ from Rust");
    CHECK(same_bits(&merged, c->box[0], 6), "threaded boxes merge to a different box");
    printf("threads: %d disjoint ranges of one mesh (pieces of %zu vertices) skinned at once, "
           "boxes merged: %s\n",
           PIECES, chunk, failures ? "FAILED" : "bit-exact with Rust");
}

/* ---- errors ---------------------------------------------------------------------- */

static int returned[64];

static void expect(const char *what, skinning_status st, const skinning_error_info *info,
                   skinning_status want) {
    CHECK(st == want, "%s: got %d (%s), want %d (%s): %s", what, st, skinning_error_message(st),
          want, skinning_error_message(want), info->message);
    CHECK(info->status == want, "%s: info.status %d", what, info->status);
    if (st == want && want > 0 && want < 64 && !returned[want]) {
        returned[want] = 1;
        printf("  %2d %-52s %s\n", want, skinning_error_message(want), info->message);
    }
}

static void error_tests(const mesh *m, const skeleton *s, const skin_case *c, float *buf) {
    skinning_influences infl, zeroed;
    skinning_influences_desc d;
    skinning_error_info info;
    skinning_status st;
    skinning_input in;
    skinning_output out;
    skinning_aabb box = skinning_aabb_empty(), box_before;
    size_t n = m->n, jc = s->joints, k;
    float w[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    uint8_t j8[4] = {0, 1, 2, 3};
    uint16_t j16[5] = {0, 1, 2, 3, 4};
    skinning_matrices ibm, lcm;
    skinning_matrices_mut wdm;
    uint16_t parents[MAX_JOINTS];

    /* A valid 4-slot f32 set to break one piece at a time (the golden's case). */
    memset(&d, 0, sizeof d);
    d.joint_type = (skinning_joint_type)c->head[0];
    d.weight_type = (skinning_weight_type)c->head[1];
    d.slots = c->head[2];
    d.vertex_count = n;
    d.joint_count = jc;
    for (k = 0; k < d.slots; k++) {
        d.joints[k] = c->joints[k];
        d.weights[k] = c->weights[k];
    }
    st = skinning_influences_init(&infl, &d, &info);
    CHECK(st == SKINNING_OK, "init: %s", info.message);
    in = input_of(m, 3);
    out = output_of(buf, n, 3, &box);
    fill(buf, 10 * n);
    box_before = box;

#define SKIN(infl_, in_, out_, backend_, flags_)                                             \
    skinning_skin_lbs(palette, jc, (infl_), (in_), (out_), (backend_), (flags_), &info)

    /* NULL pointers: the struct arguments, a plane, the descriptor, the parents. */
    st = SKIN(NULL, &in, &out, SKINNING_BACKEND_AUTO, 0);
    expect("skin, influences NULL", st, &info, SKINNING_ERROR_NULL_POINTER);
    CHECK(strcmp(info.argument, "influences") == 0, "argument %s", info.argument);
    {
        skinning_input bad = in;
        bad.positions.y = NULL;
        st = SKIN(&infl, &bad, &out, SKINNING_BACKEND_AUTO, 0);
        expect("skin, input.positions.y NULL", st, &info, SKINNING_ERROR_NULL_POINTER);
        CHECK(strcmp(info.argument, "input.positions.y") == 0, "argument %s", info.argument);
    }
    st = skinning_influences_init(&infl, NULL, &info);
    expect("init, desc NULL", st, &info, SKINNING_ERROR_NULL_POINTER);
    ibm.data = s->ib[0];
    ibm.count = jc;
    ibm.layout = SKINNING_LAYOUT_ROWS_3X4;
    lcm.data = s->locals[0];
    lcm.count = jc;
    lcm.layout = SKINNING_LAYOUT_ROWS_3X4;
    wdm.data = world;
    wdm.count = jc;
    wdm.layout = SKINNING_LAYOUT_ROWS_3X4;
    st = skinning_palette_compute(NULL, jc, ibm, lcm, NULL, wdm, palette2, jc, &info);
    expect("palette_compute, parents NULL", st, &info, SKINNING_ERROR_NULL_POINTER);

    /* Misaligned: the palette (64 bytes) and a uint16_t joint plane. */
    st = skinning_skin_lbs((const skinning_joint_matrix *)((const char *)palette + 4), jc, &infl,
                           &in, &out, SKINNING_BACKEND_AUTO, 0, &info);
    expect("skin, palette + 4 bytes", st, &info, SKINNING_ERROR_MISALIGNED);
    CHECK(info.expected == 64 && info.found == 4, "alignment %zu, offset %zu", info.expected,
          info.found);
    {
        skinning_influences_desc bad = d;
        bad.joint_type = SKINNING_JOINT_U16;
        bad.slots = 1;
        bad.vertex_count = 2;
        bad.joints[0] = (const char *)j16 + 1;
        bad.weights[0] = w;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, u16 joints at an odd address", st, &info, SKINNING_ERROR_MISALIGNED);
    }

    /* Size overflow: a plane too large for the address space, a range end past SIZE_MAX. */
    {
        skinning_influences_desc bad = d;
        /* One byte a joint: more bytes than PTRDIFF_MAX. */
        bad.vertex_count = SIZE_MAX / 2 + 1;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, SIZE_MAX / 2 + 1 vertices", st, &info, SKINNING_ERROR_SIZE_OVERFLOW);
        CHECK(strcmp(info.argument, "desc.joints[0]") == 0 && info.found == SIZE_MAX / 2 + 1,
              "overflow details");
    }
    st = skinning_skin_lbs_range(palette, jc, &infl, &in, &out, SIZE_MAX, 2,
                                 SKINNING_BACKEND_AUTO, 0, &info);
    expect("skin range, first + count overflows", st, &info, SKINNING_ERROR_SIZE_OVERFLOW);
    CHECK(info.vertex == SIZE_MAX && info.found == 2, "range overflow details");

    /* Undefined enum values and flags. */
    st = SKIN(&infl, &in, &out, 99, 0);
    expect("skin, backend 99", st, &info, SKINNING_ERROR_INVALID_ENUM);
    CHECK(info.found == 99 && strcmp(info.argument, "backend") == 0, "backend details");
    st = SKIN(&infl, &in, &out, SKINNING_BACKEND_AUTO, 2);
    expect("skin, flags 2", st, &info, SKINNING_ERROR_INVALID_ENUM);
    {
        skinning_influences_desc bad = d;
        bad.joint_type = 0;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, joint type 0", st, &info, SKINNING_ERROR_INVALID_ENUM);
        bad = d;
        bad.weight_type = 7;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, weight type 7", st, &info, SKINNING_ERROR_INVALID_ENUM);
        bad = d;
        bad.weight_sums = -1;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, weight sums -1", st, &info, SKINNING_ERROR_INVALID_ENUM);
    }
    {
        skinning_matrices bad = ibm;
        bad.layout = 0;
        st = skinning_palette_compute(s->parents, jc, bad, lcm, NULL, wdm, palette2, jc, &info);
        expect("palette_compute, layout 0", st, &info, SKINNING_ERROR_INVALID_ENUM);
    }

    /* Overlap: an output on an input, and the world transforms on the palette. */
    {
        skinning_output bad = out;
        bad.normals.x = (float *)m->plane[1];
        st = SKIN(&infl, &in, &bad, SKINNING_BACKEND_AUTO, 0);
        expect("skin, output.normals.x on input.positions.y", st, &info,
               SKINNING_ERROR_OVERLAP);
        CHECK(strcmp(info.argument, "output.normals.x") == 0, "argument %s", info.argument);
        bad = out;
        bad.bounds = (skinning_aabb *)(buf + 5);
        st = SKIN(&infl, &in, &bad, SKINNING_BACKEND_AUTO, 0);
        expect("skin, bounds inside output.positions.x", st, &info, SKINNING_ERROR_OVERLAP);
    }
    {
        skinning_matrices_mut bad = wdm;
        bad.data = (float *)palette2;
        st = skinning_palette_compute(s->parents, jc, ibm, lcm, NULL, bad, palette2, jc, &info);
        expect("palette_compute, world on palette", st, &info, SKINNING_ERROR_OVERLAP);
    }

    /* Influences no init filled. */
    memset(&zeroed, 0, sizeof zeroed);
    st = SKIN(&zeroed, &in, &out, SKINNING_BACKEND_AUTO, 0);
    expect("skin, zeroed influences", st, &info, SKINNING_ERROR_UNINITIALIZED);
    CHECK(skinning_influences_vertex_count(&zeroed) == 0, "zeroed influences have no vertices");

    /* Lengths: an output shorter than the mesh, input normals of the wrong length, the
     * palette computation's world transforms, the conversions' outputs. */
    {
        skinning_output bad = out;
        bad.positions.len = n - 1;
        st = SKIN(&infl, &in, &bad, SKINNING_BACKEND_AUTO, 0);
        expect("skin, output positions n - 1", st, &info, SKINNING_ERROR_LENGTH_MISMATCH);
        CHECK(info.stream == SKINNING_STREAM_OUT_POSITIONS && info.expected == n &&
                  info.found == n - 1,
              "length details: stream %d expected %zu found %zu", info.stream, info.expected,
              info.found);
    }
    {
        skinning_input bad = in;
        bad.normals.len = n + 1;
        st = SKIN(&infl, &bad, &out, SKINNING_BACKEND_AUTO, 0);
        CHECK(st == SKINNING_ERROR_LENGTH_MISMATCH && info.stream == SKINNING_STREAM_NORMALS,
              "input normals n + 1: %s", info.message);
    }
    {
        skinning_matrices_mut bad = wdm;
        bad.count = jc - 1;
        st = skinning_palette_compute(s->parents, jc, ibm, lcm, NULL, bad, palette2, jc, &info);
        CHECK(st == SKINNING_ERROR_LENGTH_MISMATCH &&
                  info.stream == SKINNING_STREAM_WORLD_TRANSFORMS,
              "world count - 1: %s", info.message);
    }
    st = skinning_dual_quats_from_matrices(palette, jc, dual, jc - 1, &info);
    CHECK(st == SKINNING_ERROR_LENGTH_MISMATCH && info.stream == SKINNING_STREAM_PALETTE,
          "dual quats out_len - 1: %s", info.message);

    /* An output stream without its input. */
    {
        skinning_input bad = in;
        memset(&bad.normals, 0, sizeof bad.normals);
        st = SKIN(&infl, &bad, &out, SKINNING_BACKEND_AUTO, 0);
        expect("skin, output normals without input normals", st, &info,
               SKINNING_ERROR_MISSING_INPUT);
        CHECK(info.stream == SKINNING_STREAM_NORMALS, "stream %d", info.stream);
    }

    /* Slot counts 0 and 9. */
    {
        skinning_influences_desc bad = d;
        bad.slots = 0;
        st = skinning_influences_init(&infl, &bad, &info);
        expect("init, 0 slots", st, &info, SKINNING_ERROR_INFLUENCE_COUNT);
        bad.slots = 9;
        st = skinning_influences_init(&infl, &bad, &info);
        CHECK(st == SKINNING_ERROR_INFLUENCE_COUNT && info.found == 9, "9 slots");
    }

    /* Joint out of range, weights NaN / negative / not summing to 1 / all zero. */
    {
        skinning_influences_desc small;
        float wf[4];
        uint8_t jj[4];
        memset(&small, 0, sizeof small);
        small.joint_type = SKINNING_JOINT_U8;
        small.weight_type = SKINNING_WEIGHT_F32;
        small.slots = 2;
        small.vertex_count = 2;
        small.joint_count = 4;
        small.joints[0] = jj;
        small.joints[1] = jj + 2;
        small.weights[0] = wf;
        small.weights[1] = wf + 2;
        memcpy(jj, j8, sizeof jj);
        /* vertex 0: (0, 0.5) (2, 0.5); vertex 1: (1, 0.5) (3, 0.5) */
        memcpy(wf, w, sizeof wf);
        st = skinning_influences_init(&infl, &small, &info);
        CHECK(st == SKINNING_OK, "small influences: %s", info.message);
        jj[3] = 7;
        st = skinning_influences_init(&infl, &small, &info);
        expect("init, joint 7 of 4", st, &info, SKINNING_ERROR_JOINT_OUT_OF_RANGE);
        CHECK(info.vertex == 1 && info.slot == 1 && info.joint == 7 && info.expected == 4,
              "joint details %zu %zu %zu %zu", info.vertex, info.slot, info.joint,
              info.expected);
        /* A failed init leaves the struct as it was: still the 2-vertex influences. (Its
         * bytes are opaque, some of them padding, so compare through the API.) */
        CHECK(skinning_influences_vertex_count(&infl) == 2 && skinning_influences_slots(&infl) == 2,
              "a failed init left the struct as it was");
        jj[3] = 3;
        wf[2] = NAN;
        st = skinning_influences_init(&infl, &small, &info);
        expect("init, NaN weight", st, &info, SKINNING_ERROR_WEIGHT_NOT_FINITE);
        CHECK(info.vertex == 0 && info.slot == 1 && isnan(info.value), "NaN details");
        wf[2] = -0.5f;
        st = skinning_influences_init(&infl, &small, &info);
        expect("init, weight -0.5", st, &info, SKINNING_ERROR_WEIGHT_NEGATIVE);
        wf[2] = 1.0f;
        st = skinning_influences_init(&infl, &small, &info);
        expect("init, weights summing to 1.5", st, &info, SKINNING_ERROR_WEIGHT_SUM);
        CHECK(info.vertex == 0 && info.value == 1.5f, "sum details");
        small.weight_sums = SKINNING_WEIGHT_SUMS_NEAR_ONE;
        small.tolerance = 0.75f;
        st = skinning_influences_init(&infl, &small, &info);
        CHECK(st == SKINNING_OK, "a sum of 1.5 within a tolerance of 0.75");
        small.weight_sums = SKINNING_WEIGHT_SUMS_DEFAULT;
        wf[0] = wf[2] = 0.0f;
        st = skinning_influences_init(&infl, &small, &info);
        expect("init, all-zero weights", st, &info, SKINNING_ERROR_ZERO_WEIGHTS);
        small.weight_sums = SKINNING_WEIGHT_SUMS_UNCHECKED;
        st = skinning_influences_init(&infl, &small, &info);
        CHECK(st == SKINNING_OK, "all-zero weights unchecked");
    }
    /* Back to the mesh's influences. */
    st = skinning_influences_init(&infl, &d, &info);
    CHECK(st == SKINNING_OK, "init: %s", info.message);

    /* The palette too short for the largest joint. */
    st = skinning_skin_lbs(palette, 10, &infl, &in, &out, SKINNING_BACKEND_AUTO, 0, &info);
    expect("skin, 10-entry palette", st, &info, SKINNING_ERROR_PALETTE_TOO_SHORT);
    CHECK(info.found == 10 && info.expected == skinning_influences_palette_len(&infl),
          "palette details %zu %zu", info.found, info.expected);

    /* A matrix that scales has no dual quaternion. */
    memcpy(palette2, palette, sizeof palette2);
    palette2[2].rows[1][1] *= 1.5f;
    st = skinning_dual_quats_from_matrices(palette2, jc, dual, jc, &info);
    expect("dual quats, joint 2 scaled", st, &info, SKINNING_ERROR_NOT_RIGID);
    CHECK(info.joint == 2 && info.value > 0.1f, "rigidity details");
    CHECK(same_bits(dual, s->dual, 8 * jc), "a failed conversion wrote dual quaternions");

    /* Hierarchies: a self reference, a parent past the end, too many joints. */
    memcpy(parents, s->parents, jc * sizeof parents[0]);
    parents[3] = 3;
    st = skinning_palette_compute(parents, jc, ibm, lcm, NULL, wdm, palette2, jc, &info);
    expect("palette_compute, joint 3 its own parent", st, &info, SKINNING_ERROR_PARENT_ORDER);
    CHECK(info.joint == 3 && info.found == 3, "parent order details");
    parents[3] = 50;
    st = skinning_palette_compute(parents, jc, ibm, lcm, NULL, wdm, palette2, jc, &info);
    expect("palette_compute, parent 50 of 40 joints", st, &info,
           SKINNING_ERROR_PARENT_OUT_OF_RANGE);
    {
        uint16_t *many = (uint16_t *)malloc(65537 * sizeof(uint16_t));
        skinning_matrices none;
        skinning_matrices_mut none_mut;
        if (!many) exit(3);
        for (k = 0; k < 65537; k++) many[k] = SKINNING_NO_PARENT;
        none.data = NULL;
        none.count = 0;
        none.layout = SKINNING_LAYOUT_ROWS_3X4;
        none_mut.data = NULL;
        none_mut.count = 0;
        none_mut.layout = SKINNING_LAYOUT_ROWS_3X4;
        st = skinning_palette_compute(many, 65537, none, none, NULL, none_mut, NULL, 0, &info);
        expect("palette_compute, 65537 joints", st, &info, SKINNING_ERROR_TOO_MANY_JOINTS);
        free(many);
    }

    /* A forced backend this machine cannot run. */
    {
        skinning_backend b, missing = -1;
        for (b = SKINNING_BACKEND_SCALAR; b <= SKINNING_BACKEND_PORTABLE; b++)
            if (!skinning_backend_available(b)) missing = b;
        CHECK(missing != -1, "every backend available?");
        st = SKIN(&infl, &in, &out, missing, 0);
        expect("skin, an unavailable backend", st, &info, SKINNING_ERROR_BACKEND_UNAVAILABLE);
        CHECK(strcmp(info.argument, skinning_backend_name(missing)) == 0, "backend named");
    }

    /* Sub-ranges past the influences, past a shorter input. */
    st = skinning_skin_dqs_range(dual, jc, &infl, &in, &out, n - 5, 10, SKINNING_BACKEND_AUTO, 0,
                                 &info);
    expect("skin range past the end", st, &info, SKINNING_ERROR_RANGE_OUT_OF_BOUNDS);
    CHECK(info.stream == SKINNING_STREAM_INFLUENCES && info.vertex == n - 5 &&
              info.found == n + 5 && info.expected == n,
          "range details");
    {
        skinning_input bad = in;
        bad.tangents.len = 100;
        st = skinning_skin_dqs_range(dual, jc, &infl, &bad, &out, 96, 16, SKINNING_BACKEND_AUTO,
                                     0, &info);
        CHECK(st == SKINNING_ERROR_RANGE_OUT_OF_BOUNDS &&
                  info.stream == SKINNING_STREAM_TANGENTS,
              "range past input tangents: %s", info.message);
    }

    /* No error call wrote anything. */
    CHECK(untouched(buf, 10 * n), "an error wrote output");
    CHECK(memcmp(&box, &box_before, sizeof box) == 0, "an error wrote the box");

    /* The NULL info is fine, and every code has its own text. */
    st = SKIN(NULL, &in, &out, SKINNING_BACKEND_AUTO, 0);
    CHECK(st == SKINNING_ERROR_NULL_POINTER, "NULL info");
    for (k = 0; k < 64; k++) {
        size_t l;
        const char *text = skinning_error_message((skinning_status)k);
        int known = strcmp(text, "unknown status code") != 0;
        int defined = k <= 7 || (k >= 16 && k <= 40) || k == 63;
        CHECK(known == defined, "message of %zu: %s", k, text);
        for (l = 0; l < k; l++)
            if (known && strcmp(text, skinning_error_message((skinning_status)l)) == 0)
                CHECK(0, "codes %zu and %zu share a message", l, k);
    }
#undef SKIN
}

/* ---- main ------------------------------------------------------------------------- */

int main(int argc, char **argv) {
    golden g;
    FILE *f;
    long size;
    mesh m;
    skeleton s;
    skin_case *cases;
    uint32_t *ncases;
    size_t i, k, count, nc, calls = 0, exact = 0;
    float *buf;
    const char *tags[10] = {"POSX", "POSY", "POSZ", "NRMX", "NRMY",
                            "NRMZ", "TANX", "TANY", "TANZ", "TANW"};
    skinning_backend b;

    if (argc != 2) {
        fprintf(stderr, "usage: %s GOLDEN_FILE\n", argv[0]);
        return 2;
    }
    f = fopen(argv[1], "rb");
    if (!f || fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 8 || fseek(f, 0, SEEK_SET)) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 2;
    }
    g.len = (size_t)size;
    g.pos = 8;
    g.data = (unsigned char *)malloc(g.len);
    if (!g.data || fread(g.data, 1, g.len, f) != g.len || memcmp(g.data, "SKGOLD01", 8) != 0) {
        fprintf(stderr, "%s is not a golden file\n", argv[1]);
        return 2;
    }
    fclose(f);

    printf("libskinning %s, detected backend %s; available:", skinning_version(),
           skinning_backend_name(skinning_backend_detect()));
    backends[backend_count++] = SKINNING_BACKEND_AUTO;
    for (b = SKINNING_BACKEND_SCALAR; b <= SKINNING_BACKEND_PORTABLE; b++)
        if (skinning_backend_available(b)) {
            backends[backend_count++] = b;
            printf(" %s", skinning_backend_name(b));
        }
    printf("\n");
    CHECK(skinning_backend_available(SKINNING_BACKEND_AUTO), "auto is available");
    CHECK(!skinning_backend_available(42) && skinning_backend_name(42) == NULL, "backend 42");
    CHECK(skinning_backend_detect() != SKINNING_BACKEND_AUTO, "detect names a backend");

    s.parents = (uint16_t *)record(&g, "PARS", 2, &s.joints);
    if (s.joints > MAX_JOINTS) return 2;
    s.ib[0] = (float *)record(&g, "IBRW", 4, NULL);
    s.ib[1] = (float *)record(&g, "IBCL", 4, NULL);
    s.locals[0] = (float *)record(&g, "LCRW", 4, NULL);
    s.locals[1] = (float *)record(&g, "LCCL", 4, NULL);
    s.root[0] = (float *)record(&g, "RTRW", 4, NULL);
    s.root[1] = (float *)record(&g, "RTCL", 4, NULL);
    s.world[0] = (float *)record(&g, "WDRW", 4, NULL);
    s.world[1] = (float *)record(&g, "WDCL", 4, NULL);
    s.palette = (float *)record(&g, "PALT", 4, NULL);
    s.dual = (float *)record(&g, "DUAL", 4, NULL);
    for (k = 0; k < 10; k++) m.plane[k] = (float *)record(&g, tags[k], 4, &m.n);
    ncases = (uint32_t *)record(&g, "NCAS", 4, NULL);
    nc = ncases[0];
    free(ncases);
    cases = (skin_case *)calloc(nc, sizeof *cases);
    if (!cases) return 3;
    for (i = 0; i < nc; i++) {
        skin_case *c = &cases[i];
        uint32_t *head = (uint32_t *)record(&g, "CASE", 4, &count);
        int method;
        memcpy(c->head, head, sizeof c->head);
        free(head);
        for (k = 0; k < c->head[2]; k++)
            c->joints[k] = record(&g, "JPLN", c->head[0] == SKINNING_JOINT_U8 ? 1 : 2, NULL);
        for (k = 0; k < c->head[2]; k++)
            c->weights[k] = record(&g, "WPLN",
                                   c->head[1] == SKINNING_WEIGHT_F32      ? 4
                                   : c->head[1] == SKINNING_WEIGHT_UNORM8 ? 1
                                                                          : 2,
                                   NULL);
        for (method = 0; method < 2; method++) {
            c->expected[method][0] = (float *)record(&g, "OPOS", 4, NULL);
            if (c->head[3] >= 2) c->expected[method][1] = (float *)record(&g, "ONRM", 4, NULL);
            if (c->head[3] >= 3) c->expected[method][2] = (float *)record(&g, "OTAN", 4, NULL);
            c->box[method] = (float *)record(&g, "OBOX", 4, NULL);
        }
    }
    CHECK(g.pos == g.len, "golden file has %zu bytes left over", g.len - g.pos);

    palette_tests(&s);
    printf("palette: %zu joints, 8 layout combinations, conversions and dual quaternions: %s\n",
           s.joints, failures ? "FAILED" : "bit-exact with Rust");

    buf = (float *)malloc(10 * m.n * sizeof(float));
    if (!buf) return 3;
    for (i = 0; i < nc; i++) exact += (size_t)skin_tests(&m, &cases[i], buf, &calls);
    printf("skinning: %zu cases (u8/u16 joints x f32/u8n/u16n weights x K=1..8, LBS and DQS), "
           "%d backends incl. auto, whole and split: %zu calls, %zu/%zu cases bit-exact with "
           "Rust\n",
           nc, backend_count, calls, exact, nc);

    thread_tests(&m, &cases[3 * 8 + 2], buf); /* u16 joints, f32 weights, K = 3, P+N+T */

    printf("errors (code, text, the call's message):\n");
    error_tests(&m, &s, &cases[1 * 8 + 3], buf); /* u8 joints, u8n weights, K = 4 */
    {
        int codes = 0;
        for (k = 0; k < 64; k++) codes += returned[k];
        printf("errors: %d distinct codes returned and checked\n", codes);
    }

    for (i = 0; i < nc; i++) {
        int method;
        for (k = 0; k < 8; k++) {
            free(cases[i].joints[k]);
            free(cases[i].weights[k]);
        }
        for (method = 0; method < 2; method++) {
            for (k = 0; k < 3; k++) free(cases[i].expected[method][k]);
            free(cases[i].box[method]);
        }
    }
    free(cases);
    for (k = 0; k < 10; k++) free(m.plane[k]);
    free(s.parents);
    for (k = 0; k < 2; k++) {
        free(s.ib[k]);
        free(s.locals[k]);
        free(s.root[k]);
        free(s.world[k]);
    }
    free(s.palette);
    free(s.dual);
    free(buf);
    free(g.data);
    printf("%s: %d checks, %d failed\n", failures ? "FAILED" : "PASSED", checks, failures);
    return failures ? 1 : 0;
}
