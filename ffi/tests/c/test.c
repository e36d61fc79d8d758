/* C test of the minicell ABI: runs a short simulation through every entry
 * point and checks that bad input is reported as a status code plus a
 * message. Built and run by ffi/tests/c_abi.rs (static and shared library),
 * or by hand with ffi/tests/c/run.sh. Exit status 0 = all checks passed. */
#include "minicell.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int checks = 0;

#define CHECK(cond)                                                                      \
    do {                                                                                 \
        checks++;                                                                        \
        if (!(cond)) {                                                                   \
            fprintf(stderr, "%s:%d: check failed: %s\n  last error: [%s] %s\n", __FILE__, \
                    __LINE__, #cond, minicell_status_name(minicell_last_error_code()),    \
                    minicell_last_error());                                              \
            exit(1);                                                                     \
        }                                                                                \
    } while (0)

#define CHECK_OK(call) CHECK((call) == MINICELL_STATUS_OK)

/* expects `call` to fail with `status` and a message containing `needle` */
#define CHECK_ERR(call, status, needle)                                                  \
    do {                                                                                 \
        MinicellStatus st_ = (call);                                                     \
        CHECK(st_ == (status));                                                          \
        CHECK(minicell_last_error_code() == (status));                                   \
        CHECK(strstr(minicell_last_error(), (needle)) != NULL);                          \
        printf("  expected error %-34s %s\n", minicell_status_name(st_),                 \
               minicell_last_error());                                                   \
    } while (0)

/* ---- a host-defined external field: gravity U = g * sum z ---------------- */
typedef struct {
    double g;
    long calls;
} Gravity;

static double gravity_delta(void *user, uint32_t vertex, const double *old_pos,
                            const double *new_pos, uint32_t is_protein) {
    Gravity *grav = (Gravity *)user;
    (void)vertex;
    (void)is_protein;
    grav->calls++;
    return grav->g * (new_pos[2] - old_pos[2]);
}

static double gravity_total(void *user, const double *positions, size_t n) {
    const Gravity *grav = (const Gravity *)user;
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += positions[3 * i + 2];
    return grav->g * s;
}

static int finite3(const double v[3]) {
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

static double *copy_positions(const MinicellSim *sim, size_t *len) {
    size_t need = 0;
    CHECK_OK(minicell_get_positions(sim, NULL, 0, &need));
    double *buf = (double *)malloc(need * sizeof(double));
    CHECK(buf != NULL);
    CHECK_OK(minicell_get_positions(sim, buf, need, len));
    return buf;
}

int main(void) {
    MinicellSim *sim = NULL;
    MinicellParams p;

    /* ---- library information ---- */
    CHECK(minicell_abi_version() == MINICELL_ABI_VERSION);
    CHECK(strlen(minicell_version()) > 0);
    CHECK(strcmp(minicell_status_name(MINICELL_STATUS_SCENE), "MINICELL_STATUS_SCENE") == 0);
    CHECK(strcmp(minicell_status_name(99), "MINICELL_STATUS_UNKNOWN") == 0);
    printf("minicell %s, ABI %u\n", minicell_version(), minicell_abi_version());

    /* ---- bad input is an error code plus a message, never a crash ---- */
    printf("error reporting:\n");
    CHECK_ERR(minicell_create_from_scene(NULL, &sim), MINICELL_STATUS_NULL_POINTER, "scene");
    CHECK(sim == NULL);
    CHECK_ERR(minicell_create_from_scene("seed = 1\n[mesh]\nnshell = 4\nkapa = 3", &sim),
              MINICELL_STATUS_SCENE, "scene:4:1: key `mesh.kapa` = 3: unknown field `kapa`");
    CHECK(sim == NULL);
    CHECK_ERR(minicell_create_from_scene("seed = 1\n[mesh]\nnshell = \"four\"", &sim),
              MINICELL_STATUS_SCENE, "key `mesh.nshell`");
    CHECK_ERR(minicell_create_from_scene("seed = 1\n[mesh]\nnshell = 4\n[physics]\nkappa = -1.0",
                                         &sim),
              MINICELL_STATUS_SCENE, "physics.bending_rigidity = -1 is out of range (allowed:");
    CHECK_ERR(minicell_create_from_scene("nshell 4", &sim), MINICELL_STATUS_SCENE, "scene:1:");
    CHECK_OK(minicell_params_default(&p));
    p.bending_rigidity = -1.0;
    CHECK_ERR(minicell_create(&p, &sim), MINICELL_STATUS_INVALID_ARGUMENT, "bending_rigidity");
    CHECK_OK(minicell_params_default(&p));
    p.nshell = 0;
    CHECK_ERR(minicell_create(&p, &sim), MINICELL_STATUS_INVALID_ARGUMENT, "nshell");
    CHECK_OK(minicell_params_default(&p));
    p.nshell = 3;
    p.n_proteins = 1000;
    CHECK_ERR(minicell_create(&p, &sim), MINICELL_STATUS_INVALID_ARGUMENT, "proteins");
    CHECK_OK(minicell_params_default(&p));
    p.max_bond_length = 2.0;
    CHECK_ERR(minicell_create(&p, &sim), MINICELL_STATUS_INVALID_ARGUMENT, "max_bond");
    CHECK_ERR(minicell_create(NULL, &sim), MINICELL_STATUS_NULL_POINTER, "params");
    CHECK_ERR(minicell_create(&p, NULL), MINICELL_STATUS_NULL_POINTER, "out");
    CHECK_ERR(minicell_step(NULL, 1), MINICELL_STATUS_NULL_POINTER, "sim");
    CHECK_ERR(minicell_params_default(NULL), MINICELL_STATUS_NULL_POINTER, "out");
    CHECK_ERR(minicell_create_from_checkpoint("{\"not\": \"a checkpoint\"}", &sim),
              MINICELL_STATUS_CHECKPOINT, "checkpoint");
    minicell_free(NULL); /* a no-op */

    /* snprintf-style copy of the message, truncated */
    {
        char small[8];
        size_t len = minicell_last_error_message(small, sizeof small);
        CHECK(len == strlen(minicell_last_error()));
        CHECK(len > 7 && strlen(small) == 7);
        CHECK(minicell_last_error_message(NULL, 0) == len);
    }

    /* ---- parameters layered with a scene ---- */
    CHECK_OK(minicell_params_default(&p));
    CHECK(p.nshell == 17 && p.bending_rigidity == 20.0 && isnan(p.substrate_height));
    CHECK_OK(minicell_params_apply_scene(&p, "seed = 3  # comment\n[mesh]\nnshell = 5\n"
                                             "[proteins]\ncount = 6\n"
                                             "[physics]\nactive_force = 1.5\nadhesion_strength = 2.0"));
    CHECK(p.nshell == 5 && p.n_proteins == 6 && p.seed == 3 && p.active_force == 1.5);
    CHECK(p.bending_rigidity == 20.0); /* not named by the scene: kept */
    CHECK_ERR(minicell_params_apply_scene(&p, "[physics]\nactive_force = -1.0"), MINICELL_STATUS_SCENE,
              "physics.active_force = -1 is out of range");
    CHECK(p.active_force == 1.5); /* unchanged by the failed call */

    /* ---- a short simulation ---- */
    CHECK_OK(minicell_create(&p, &sim));
    CHECK(sim != NULL);
    CHECK(strcmp(minicell_last_error(), "") == 0);
    size_t nv = 0, nt = 0, nb = 0;
    CHECK_OK(minicell_get_sizes(sim, &nv, &nt, &nb));
    CHECK(nv == 5 * 5 * 5 + 2 && nt == 2 * nv - 4 && nb == 3 * nv - 6);
    CHECK_OK(minicell_step(sim, 30));

    MinicellObservables obs;
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.sweeps == 30 && obs.n_vertices == nv && obs.n_proteins == 6);
    CHECK(isfinite(obs.bending_energy) && obs.bending_energy > 0.0);
    CHECK(isfinite(obs.binding_energy) && obs.binding_energy <= 0.0);
    CHECK(isfinite(obs.adhesion_energy) && obs.adhesion_energy <= 0.0);
    CHECK(obs.adhesion_energy == -2.0 * (double)obs.adhered_count);
    CHECK(isfinite(obs.total_energy));
    CHECK(finite3(obs.center_of_mass) && finite3(obs.active_force) && finite3(obs.shear_force));
    CHECK(obs.vertex_acceptance > 0.0 && obs.vertex_acceptance <= 1.0);
    CHECK(obs.flip_acceptance >= 0.0 && obs.flip_acceptance <= 1.0);
    CHECK(obs.vertex_attempted == 30 * nv);
    CHECK(obs.area > 0.0 && obs.volume > 0.0 && obs.min_z >= obs.substrate_height);
    printf("after %llu sweeps: W_b = %.4f, W_d = %.1f, W_ad = %.1f, N_ad = %llu, "
           "acc(vertex) = %.3f, acc(flip) = %.3f\n",
           (unsigned long long)obs.sweeps, obs.bending_energy, obs.binding_energy,
           obs.adhesion_energy, (unsigned long long)obs.adhered_count, obs.vertex_acceptance,
           obs.flip_acceptance);

    /* ---- caller buffers: size query, too small, exact ---- */
    size_t need = 0;
    CHECK_OK(minicell_get_positions(sim, NULL, 0, &need));
    CHECK(need == 3 * nv);
    double tiny[3];
    need = 0;
    CHECK_ERR(minicell_get_positions(sim, tiny, 3, &need), MINICELL_STATUS_BUFFER_TOO_SMALL,
              "needed");
    CHECK(need == 3 * nv); /* the required length is reported even on failure */
    CHECK_ERR(minicell_get_positions(sim, NULL, 5, &need), MINICELL_STATUS_NULL_POINTER, "buf");
    size_t len = 0;
    double *pos = copy_positions(sim, &len);
    const double *view = NULL;
    size_t view_n = 0;
    CHECK_OK(minicell_positions_view(sim, &view, &view_n));
    CHECK(view_n == nv && memcmp(view, pos, len * sizeof(double)) == 0);

    uint32_t *tris = (uint32_t *)malloc(3 * nt * sizeof(uint32_t));
    CHECK_OK(minicell_get_triangles(sim, tris, 3 * nt, &need));
    CHECK(need == 3 * nt);
    for (size_t i = 0; i < 3 * nt; i++) CHECK(tris[i] < nv);
    uint32_t *bonds = (uint32_t *)malloc(2 * nb * sizeof(uint32_t));
    CHECK_OK(minicell_get_bonds(sim, bonds, 2 * nb, &need));
    for (size_t i = 0; i < nb; i++) CHECK(bonds[2 * i] < bonds[2 * i + 1] && bonds[2 * i + 1] < nv);

    double *normals = (double *)malloc(3 * nv * sizeof(double));
    CHECK_OK(minicell_get_vertex_field(sim, MINICELL_FIELD_NORMAL, normals, 3 * nv, &need));
    for (size_t i = 0; i < nv; i++) {
        const double *n = normals + 3 * i;
        CHECK(fabs(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0) < 1e-9);
    }
    double *areas = (double *)malloc(nv * sizeof(double));
    CHECK_OK(minicell_get_vertex_field(sim, MINICELL_FIELD_AREA, areas, nv, &need));
    double area_sum = 0.0;
    for (size_t i = 0; i < nv; i++) area_sum += areas[i];
    CHECK(fabs(area_sum - obs.area) < 1e-8 * obs.area);
    CHECK_ERR(minicell_get_vertex_field(sim, 42, normals, 3 * nv, &need),
              MINICELL_STATUS_INVALID_ARGUMENT, "MINICELL_FIELD_");

    /* ---- protein flags: read, clear, restore ---- */
    uint8_t *flags = (uint8_t *)malloc(nv);
    CHECK_OK(minicell_get_protein_flags(sim, flags, nv, &need));
    size_t np = 0;
    for (size_t i = 0; i < nv; i++) np += flags[i];
    CHECK(np == 6);
    uint8_t *none = (uint8_t *)calloc(nv, 1);
    CHECK_OK(minicell_set_protein_flags(sim, none, nv));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.n_proteins == 0 && obs.binding_energy == 0.0);
    CHECK_ERR(minicell_set_protein_flags(sim, none, nv - 1), MINICELL_STATUS_INVALID_ARGUMENT,
              "protein flags");
    CHECK_OK(minicell_set_protein_flags(sim, flags, nv));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.n_proteins == 6);

    /* ---- positions from the host: rejected when they break a constraint ---- */
    double *moved = (double *)malloc(len * sizeof(double));
    for (size_t i = 0; i < len; i++) moved[i] = i % 3 == 2 ? pos[i] : 2.0 * pos[i]; /* stretch in x, y */
    CHECK_ERR(minicell_set_positions(sim, moved, len), MINICELL_STATUS_CONSTRAINT, "bond");
    CHECK_OK(minicell_positions_view(sim, &view, &view_n));
    CHECK(memcmp(view, pos, len * sizeof(double)) == 0); /* nothing changed */
    CHECK_ERR(minicell_set_positions(sim, pos, len - 3), MINICELL_STATUS_INVALID_ARGUMENT,
              "expected");
    for (size_t i = 0; i < nv; i++) {
        moved[3 * i] = pos[3 * i] + 0.25; /* a rigid shift is fine */
        moved[3 * i + 1] = pos[3 * i + 1];
        moved[3 * i + 2] = pos[3 * i + 2] + 0.5;
    }
    CHECK_OK(minicell_set_positions(sim, moved, len));
    CHECK_OK(minicell_positions_view(sim, &view, &view_n));
    CHECK(view[0] == pos[0] + 0.25);

    /* ---- the host moves the substrate and changes the shear ---- */
    CHECK_OK(minicell_get_observables(sim, &obs));
    double z0 = obs.substrate_height;
    CHECK_ERR(minicell_set_substrate(sim, obs.min_z + 1.0), MINICELL_STATUS_CONSTRAINT,
              "below it");
    CHECK_OK(minicell_set_substrate(sim, obs.min_z));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.substrate_height > z0);
    CHECK_ERR(minicell_set_substrate(sim, NAN), MINICELL_STATUS_INVALID_ARGUMENT, "not finite");
    CHECK_OK(minicell_set_shear(sim, 0.01, 0.0, 0.0, 2.0));
    CHECK_ERR(minicell_set_shear(sim, -0.01, 0.0, 1.0, 0.0), MINICELL_STATUS_INVALID_ARGUMENT,
              "shear_rate");
    CHECK_ERR(minicell_set_shear(sim, 0.01, 0.0, 0.0, 0.0), MINICELL_STATUS_INVALID_ARGUMENT,
              "shear_direction");
    CHECK_OK(minicell_get_params(sim, &p));
    CHECK(p.shear_rate == 0.01 && p.shear_direction_y == 2.0); /* failed calls changed nothing */
    CHECK_OK(minicell_set_active_force(sim, 2.0));
    CHECK_OK(minicell_set_adhesion(sim, 3.0, 1.0));
    CHECK_ERR(minicell_set_step_size(sim, 0.0), MINICELL_STATUS_INVALID_ARGUMENT, "step_size");
    CHECK_OK(minicell_step(sim, 20));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.shear_force[1] > 0.0 && obs.max_shear_force > 0.0);
    CHECK(isfinite(obs.total_energy) && obs.min_z >= obs.substrate_height);
    printf("with shear along +y: F_shear = (%.4f, %.4f, %.4f), W_ad = %.1f\n", obs.shear_force[0],
           obs.shear_force[1], obs.shear_force[2], obs.adhesion_energy);

    /* ---- the host's own external field ---- */
    Gravity grav = {0.05, 0};
    MinicellExternalTerm term = {gravity_delta, gravity_total, &grav, 0};
    CHECK_OK(minicell_set_external_term(sim, &term));
    CHECK_OK(minicell_step(sim, 10));
    CHECK(grav.calls > 0);
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK_OK(minicell_positions_view(sim, &view, &view_n));
    CHECK(fabs(obs.external_energy - gravity_total(&grav, view, view_n)) < 1e-9);
    MinicellExternalTerm bad = {NULL, NULL, NULL, 0};
    CHECK_ERR(minicell_set_external_term(sim, &bad), MINICELL_STATUS_NULL_POINTER, "delta");
    CHECK_OK(minicell_set_external_term(sim, NULL));
    printf("external gravity: %ld callbacks, U = %.4f\n", grav.calls, obs.external_energy);

    /* ---- checkpoint and bit-identical continuation ---- */
    CHECK_OK(minicell_save_checkpoint(sim, NULL, 0, &need));
    char *cp = (char *)malloc(need);
    CHECK_ERR(minicell_save_checkpoint(sim, cp, need - 1, &need), MINICELL_STATUS_BUFFER_TOO_SMALL,
              "bytes");
    CHECK_OK(minicell_save_checkpoint(sim, cp, need, &need));
    CHECK(strlen(cp) + 1 == need);
    MinicellSim *copy = NULL;
    CHECK_OK(minicell_create_from_checkpoint(cp, &copy));
    CHECK_OK(minicell_step(sim, 10));
    CHECK_OK(minicell_step(copy, 10));
    size_t la = 0, lb = 0;
    double *a = copy_positions(sim, &la);
    double *b = copy_positions(copy, &lb);
    CHECK(la == lb && memcmp(a, b, la * sizeof(double)) == 0);
    CHECK_OK(minicell_check_invariants(copy));
    minicell_free(copy);

    /* ---- a mesh from the host: the current one, handed back ---- */
    CHECK_OK(minicell_get_triangles(sim, tris, 3 * nt, &need));
    CHECK_OK(minicell_params_default(&p));
    p.n_proteins = 0;
    CHECK_OK(minicell_create_with_mesh(&p, a, nv, tris, nt, &copy));
    CHECK_OK(minicell_step(copy, 5));
    CHECK_OK(minicell_check_invariants(copy));
    minicell_free(copy);
    copy = NULL;
    CHECK_ERR(minicell_create_with_mesh(&p, a, nv, tris, nt - 1, &copy),
              MINICELL_STATUS_INVALID_ARGUMENT, "mesh");
    CHECK(copy == NULL);

    CHECK_OK(minicell_recenter_xy(sim));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(fabs(obs.center_of_mass[0]) < 1e-9 && fabs(obs.center_of_mass[1]) < 1e-9);
    CHECK_OK(minicell_reset_stats(sim));
    CHECK_OK(minicell_get_observables(sim, &obs));
    CHECK(obs.vertex_attempted == 0);
    CHECK_OK(minicell_check_invariants(sim));
    minicell_free(sim);

    free(pos);
    free(moved);
    free(tris);
    free(bonds);
    free(normals);
    free(areas);
    free(flags);
    free(none);
    free(cp);
    free(a);
    free(b);
    printf("C test: %d checks passed\n", checks);
    return 0;
}
