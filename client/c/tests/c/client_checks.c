/*
 * client_checks.c: the C client against a real torqued server, driven by
 * tests/tests/c_client.rs (which starts, kills and restarts the server and
 * compares the numbers with the reference data).
 *
 *   client_checks rows INSTANCE MODEL N      stdin: N rows of q qd qdd tau;
 *                                            prints each operation's rows, one
 *                                            configuration at a time and batched
 *   client_checks nan INSTANCE MODEL         a NaN in qd of configuration 1
 *   client_checks unknown-model INSTANCE
 *   client_checks no-server INSTANCE
 *   client_checks gone INSTANCE MODEL        gravity calls until the server is
 *                                            killed, then until it is back
 *   client_checks no-alloc INSTANCE MODEL    counts malloc calls during calls
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "torqued.h"

/* Counting allocator: this executable's malloc family overrides libc's for
 * the whole process (the client library included) and counts while armed. */
extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);
static volatile int counting = 0;
static volatile long allocations = 0;
void *malloc(size_t size) {
    if (counting) allocations++;
    return __libc_malloc(size);
}
void *calloc(size_t count, size_t size) {
    if (counting) allocations++;
    return __libc_calloc(count, size);
}
void *realloc(void *p, size_t size) {
    if (counting) allocations++;
    return __libc_realloc(p, size);
}
int posix_memalign(void **out, size_t align, size_t size) {
    if (counting) allocations++;
    void *p = __libc_memalign(align, size);
    if (!p) return 12; /* ENOMEM */
    *out = p;
    return 0;
}
void *aligned_alloc(size_t align, size_t size) {
    if (counting) allocations++;
    return __libc_memalign(align, size);
}
void *memalign(size_t align, size_t size) {
    if (counting) allocations++;
    return __libc_memalign(align, size);
}

static double now_unix_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_REALTIME, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static void print_row(const char *what, int k, const double *v, size_t len) {
    printf("%s %d", what, k);
    for (size_t i = 0; i < len; i++) printf(" %.17g", v[i]);
    printf("\n");
}

static void fail(const char *what, torqued_status s, const torqued_model *m) {
    printf("FAIL %s %s %s\n", what, torqued_status_name(s), torqued_last_error(m));
    exit(1);
}

static torqued_client *open_client(const char *instance) {
    torqued_client *c = NULL;
    torqued_status s = torqued_client_open(instance, &c);
    if (s != TORQUED_OK) fail("open", s, NULL);
    return c;
}

static torqued_model *open_model(torqued_client *c, const char *name) {
    torqued_model *m = NULL;
    torqued_status s = torqued_model_open(c, name, &m);
    if (s != TORQUED_OK) fail("model", s, NULL);
    return m;
}

static int rows(const char *instance, const char *name, int n) {
    torqued_client *c = open_client(instance);
    torqued_model *m = open_model(c, name);
    size_t nq = torqued_model_nq(m), nv = torqued_model_dof(m);
    double *q = malloc(sizeof(double) * n * nq), *qd = malloc(sizeof(double) * n * nv);
    double *qdd = malloc(sizeof(double) * n * nv), *tau = malloc(sizeof(double) * n * nv);
    double *out = malloc(sizeof(double) * n * nv * nv);
    for (int k = 0; k < n; k++) {
        for (size_t i = 0; i < nq; i++) if (scanf("%lf", &q[k * nq + i]) != 1) return 2;
        for (size_t i = 0; i < nv; i++) if (scanf("%lf", &qd[k * nv + i]) != 1) return 2;
        for (size_t i = 0; i < nv; i++) if (scanf("%lf", &qdd[k * nv + i]) != 1) return 2;
        for (size_t i = 0; i < nv; i++) if (scanf("%lf", &tau[k * nv + i]) != 1) return 2;
    }
    torqued_status s;
    /* One configuration at a time, then all n in one batch. */
    for (int batched = 0; batched < 2; batched++) {
        const char *tag = batched ? "batch" : "one";
        char what[32];
        int calls = batched ? 1 : n, per = batched ? n : 1;
        for (int call = 0; call < calls; call++) {
            int k0 = batched ? 0 : call;
            s = torqued_rnea(m, per, q + k0 * nq, qd + k0 * nv, qdd + k0 * nv, out);
            if (s != TORQUED_OK) fail("rnea", s, m);
            snprintf(what, sizeof what, "%s-tau", tag);
            for (int k = 0; k < per; k++) print_row(what, k0 + k, out + k * nv, nv);
            s = torqued_gravity(m, per, q + k0 * nq, out);
            if (s != TORQUED_OK) fail("gravity", s, m);
            snprintf(what, sizeof what, "%s-gravity", tag);
            for (int k = 0; k < per; k++) print_row(what, k0 + k, out + k * nv, nv);
            s = torqued_nle(m, per, q + k0 * nq, qd + k0 * nv, out);
            if (s != TORQUED_OK) fail("nle", s, m);
            snprintf(what, sizeof what, "%s-nle", tag);
            for (int k = 0; k < per; k++) print_row(what, k0 + k, out + k * nv, nv);
            s = torqued_mass_matrix(m, per, q + k0 * nq, out);
            if (s != TORQUED_OK) fail("mass", s, m);
            snprintf(what, sizeof what, "%s-M", tag);
            for (int k = 0; k < per; k++) print_row(what, k0 + k, out + k * nv * nv, nv * nv);
            s = torqued_forward(m, per, q + k0 * nq, qd + k0 * nv, tau + k0 * nv, out);
            if (s != TORQUED_OK) fail("forward", s, m);
            snprintf(what, sizeof what, "%s-qdd", tag);
            for (int k = 0; k < per; k++) print_row(what, k0 + k, out + k * nv, nv);
        }
    }
    /* Kinematics of the last link, batched. */
    const char *link = torqued_model_link_name(m, torqued_model_link_count(m) - 1);
    double *rotation = malloc(sizeof(double) * n * 9), *p = malloc(sizeof(double) * n * 3);
    s = torqued_frame_placement(m, n, q, link, rotation, p);
    if (s != TORQUED_OK) fail("frame", s, m);
    for (int k = 0; k < n; k++) print_row("frame-p", k, p + 3 * k, 3);
    s = torqued_jacobian(m, 1, q, "no such link", TORQUED_REFERENCE_WORLD, out);
    printf("unknown-link %s %s\n", torqued_status_name(s), torqued_last_error(m));
    torqued_model_close(m);
    torqued_client_close(c);
    return 0;
}

static int nan_input(const char *instance, const char *name) {
    torqued_client *c = open_client(instance);
    torqued_model *m = open_model(c, name);
    size_t nq = torqued_model_nq(m), nv = torqued_model_dof(m);
    double q[3 * 64] = {0}, qd[3 * 64] = {0}, qdd[3 * 64] = {0}, tau[3 * 64];
    if (nq > 64) return 2;
    qd[1 * nv + 2] = NAN;
    torqued_status s = torqued_rnea(m, 3, q, qd, qdd, tau);
    printf("status %s\nconfiguration %lld\nfield %s\nmessage %s\n", torqued_status_name(s),
           (long long)torqued_last_error_configuration(m), torqued_last_error_field(m),
           torqued_last_error(m));
    s = torqued_rnea(m, 1, q, NULL, qdd, tau);
    printf("null %s %s\n", torqued_status_name(s), torqued_last_error(m));
    s = torqued_gravity(m, 0, q, tau);
    printf("empty %s\n", torqued_status_name(s));
    torqued_model_close(m);
    torqued_client_close(c);
    return 0;
}

static int unknown_model(const char *instance) {
    torqued_client *c = open_client(instance);
    torqued_model *m = NULL;
    torqued_status s = torqued_model_open(c, "no-such-model", &m);
    printf("status %s\nnull %d\nmessage %s\n", torqued_status_name(s), m == NULL,
           torqued_last_error(NULL));
    torqued_client_close(c);
    return 0;
}

static int no_server(const char *instance) {
    torqued_client *c = NULL;
    torqued_status s = torqued_client_open(instance, &c);
    printf("status %s\nnull %d\nmessage %s\n", torqued_status_name(s), c == NULL,
           torqued_last_error(NULL));
    return 0;
}

static int gone(const char *instance, const char *name) {
    torqued_options options = torqued_options_default();
    options.timeout_ms = 2000;
    options.reattach_timeout_ms = 0;
    torqued_client *c = NULL;
    torqued_status s = torqued_client_open_with(instance, &options, &c);
    if (s != TORQUED_OK) fail("open", s, NULL);
    torqued_model *m = open_model(c, name);
    double q[64] = {0}, tau[64];
    printf("ready\n");
    fflush(stdout);
    for (;;) {
        s = torqued_gravity(m, 1, q, tau);
        if (s != TORQUED_OK) break;
    }
    printf("failed %s %.3f %s\n", torqued_status_name(s), now_unix_ms(), torqued_last_error(m));
    fflush(stdout);
    /* The next calls look for a server started again on the instance. */
    for (int tries = 0; tries < 1000; tries++) {
        s = torqued_gravity(m, 1, q, tau);
        if (s == TORQUED_OK) {
            printf("again %s\n", torqued_status_name(s));
            torqued_model_close(m);
            torqued_client_close(c);
            return 0;
        }
        struct timespec pause = {0, 20 * 1000 * 1000};
        nanosleep(&pause, NULL);
    }
    printf("never-again %s %s\n", torqued_status_name(s), torqued_last_error(m));
    return 1;
}

static int no_alloc(const char *instance, const char *name) {
    torqued_client *c = open_client(instance);
    torqued_model *m = open_model(c, name);
    size_t nq = torqued_model_nq(m);
    if (nq > 64) return 2;
    double q[4 * 64] = {0}, qd[4 * 64] = {0}, out[4 * 64 * 64];
    double rotation[4 * 9], p[4 * 3], com[4 * 3];
    const char *link = torqued_model_link_name(m, torqued_model_link_count(m) - 1);
    for (int round = 0; round < 2; round++) {
        /* Round 0 warms up; round 1 counts. */
        counting = round == 1;
        for (int i = 0; i < 100; i++) {
            if (torqued_gravity(m, 1, q, out) != TORQUED_OK) fail("gravity", 1, m);
            if (torqued_rnea(m, 1, q, qd, qd, out) != TORQUED_OK) fail("rnea", 1, m);
            if (torqued_mass_matrix(m, 1, q, out) != TORQUED_OK) fail("M", 1, m);
            if (torqued_forward(m, 4, q, qd, qd, out) != TORQUED_OK) fail("forward", 1, m);
            if (torqued_frame_placement(m, 1, q, link, rotation, p) != TORQUED_OK) fail("frame", 1, m);
            if (torqued_jacobian(m, 1, q, link, TORQUED_REFERENCE_LOCAL, out) != TORQUED_OK) fail("J", 1, m);
            if (torqued_com(m, 4, q, com, out) != TORQUED_OK) fail("com", 1, m);
        }
        counting = 0;
    }
    printf("allocations %ld\n", allocations);
    torqued_model_close(m);
    torqued_client_close(c);
    return 0;
}

int main(int argc, char **argv) {
    if (argc >= 5 && !strcmp(argv[1], "rows")) return rows(argv[2], argv[3], atoi(argv[4]));
    if (argc >= 4 && !strcmp(argv[1], "nan")) return nan_input(argv[2], argv[3]);
    if (argc >= 3 && !strcmp(argv[1], "unknown-model")) return unknown_model(argv[2]);
    if (argc >= 3 && !strcmp(argv[1], "no-server")) return no_server(argv[2]);
    if (argc >= 4 && !strcmp(argv[1], "gone")) return gone(argv[2], argv[3]);
    if (argc >= 4 && !strcmp(argv[1], "no-alloc")) return no_alloc(argv[2], argv[3]);
    fprintf(stderr, "usage: see the comment at the top of client_checks.c\n");
    return 2;
}
