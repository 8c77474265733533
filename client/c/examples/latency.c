/*
 * latency.c: one configuration's round trip from C, measured as `torquectl bench latency`
 * measures the Rust client's, so that the two can be compared in the same run
 * (bench/c_latency.sh alternates them).
 *
 *   ./latency [MODEL [N [INSTANCE [spin|wait|busy [OP]]]]]   (defaults: panda 100000
 *             $TORQUED_INSTANCE spin rnea; OP is rnea, gravity, mass-matrix, nle or forward)
 *
 * Like torquectl it cycles through 1024 configurations, makes 2000 untimed requests first,
 * times each of the N requests with CLOCK_MONOTONIC and reads the percentiles off the sorted
 * samples. It prints one JSON object: {"model", "op", "dof", "n", "mode", "min_us",
 * "mean_us", "p50_us", "p90_us", "p99_us", "p999_us", "max_us"} (times in microseconds).
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "torqued.h"

#define PAYLOADS 1024
#define WARMUP 2000

static long long now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1000000000LL + t.tv_nsec;
}

static int compare(const void *a, const void *b) {
    long long x = *(const long long *)a, y = *(const long long *)b;
    return (x > y) - (x < y);
}

/* A small deterministic generator: the configurations need to differ, not to be random. */
static double uniform(uint64_t *state) {
    *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*state >> 11) / 9007199254740992.0;
}

static double percentile(const long long *sorted_ns, long n, double p) {
    return sorted_ns[(long)llround((double)(n - 1) * p)] / 1e3;
}

int main(int argc, char **argv) {
    const char *model_name = argc > 1 ? argv[1] : "panda";
    long n = argc > 2 ? atol(argv[2]) : 100000;
    const char *instance = argc > 3 ? argv[3] : NULL;
    const char *mode = argc > 4 ? argv[4] : "spin";
    const char *op = argc > 5 ? argv[5] : "rnea";
    if (n < 1) {
        fprintf(stderr, "N must be at least 1\n");
        return 2;
    }
    torqued_options options = torqued_options_default();
    if (strcmp(mode, "spin") == 0) {
        options.polling = TORQUED_POLLING_SPIN;
    } else if (strcmp(mode, "wait") == 0) {
        options.polling = TORQUED_POLLING_SLEEP;
    } else if (strcmp(mode, "busy") == 0) {
        options.polling = TORQUED_POLLING_BUSY;
    } else {
        fprintf(stderr, "mode must be spin, wait or busy, not %s\n", mode);
        return 2;
    }
    torqued_client *client = NULL;
    torqued_status s = torqued_client_open_with(instance, &options, &client);
    if (s != TORQUED_OK) {
        fprintf(stderr, "%s: %s\n", torqued_status_name(s), torqued_last_error(NULL));
        return 1;
    }
    torqued_model *model = NULL;
    s = torqued_model_open(client, model_name, &model);
    if (s != TORQUED_OK) {
        fprintf(stderr, "%s: %s\n", torqued_status_name(s), torqued_last_error(NULL));
        torqued_client_close(client);
        return 1;
    }
    size_t nq = torqued_model_nq(model), nv = torqued_model_dof(model);
    size_t stride = nq + 2 * nv;
    double *inputs = malloc(PAYLOADS * stride * sizeof(double));
    double *result = malloc(nv * nv * sizeof(double));
    long long *latency_ns = malloc((size_t)n * sizeof(long long));
    if (!inputs || !result || !latency_ns) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    uint64_t state = 42;
    for (size_t k = 0; k < PAYLOADS; k++) {
        double *c = inputs + k * stride;
        for (size_t i = 0; i < stride; i++) c[i] = (2.0 * uniform(&state) - 1.0) * M_PI;
        if (nq > nv) { /* a free-flyer: a unit quaternion in q[3..7] */
            double norm = sqrt(c[3] * c[3] + c[4] * c[4] + c[5] * c[5] + c[6] * c[6]);
            for (int i = 3; i < 7; i++) c[i] /= norm;
        }
    }
    long failed = 0;
    for (long i = 0; i < WARMUP + n; i++) {
        const double *q = inputs + (size_t)(i % PAYLOADS) * stride, *qd = q + nq, *third = qd + nv;
        long long t0 = now_ns();
        if (strcmp(op, "rnea") == 0) {
            s = torqued_rnea(model, 1, q, qd, third, result);
        } else if (strcmp(op, "gravity") == 0) {
            s = torqued_gravity(model, 1, q, result);
        } else if (strcmp(op, "mass-matrix") == 0) {
            s = torqued_mass_matrix(model, 1, q, result);
        } else if (strcmp(op, "nle") == 0) {
            s = torqued_nle(model, 1, q, qd, result);
        } else if (strcmp(op, "forward") == 0) {
            s = torqued_forward(model, 1, q, qd, third, result);
        } else {
            fprintf(stderr, "unknown op %s\n", op);
            return 2;
        }
        long long elapsed = now_ns() - t0;
        if (s != TORQUED_OK) {
            failed++;
            fprintf(stderr, "request %ld: %s: %s\n", i, torqued_status_name(s), torqued_last_error(model));
            if (s == TORQUED_SERVER_GONE || s == TORQUED_NO_SERVER) return 1;
        }
        if (i >= WARMUP) latency_ns[i - WARMUP] = elapsed;
    }
    double sum = 0;
    for (long i = 0; i < n; i++) sum += (double)latency_ns[i];
    qsort(latency_ns, (size_t)n, sizeof(long long), compare);
    printf("{\"model\": \"%s\", \"op\": \"%s\", \"dof\": %zu, \"n\": %ld, \"mode\": \"%s\", "
           "\"min_us\": %.3f, \"mean_us\": %.3f, \"p50_us\": %.3f, \"p90_us\": %.3f, "
           "\"p99_us\": %.3f, \"p999_us\": %.3f, \"max_us\": %.3f, \"failed\": %ld}\n",
           model_name, op, nv, n, mode, latency_ns[0] / 1e3, sum / (double)n / 1e3,
           percentile(latency_ns, n, 0.5), percentile(latency_ns, n, 0.9),
           percentile(latency_ns, n, 0.99), percentile(latency_ns, n, 0.999),
           latency_ns[n - 1] / 1e3, failed);
    free(inputs);
    free(result);
    free(latency_ns);
    torqued_model_close(model);
    torqued_client_close(client);
    return failed ? 1 : 0;
}
