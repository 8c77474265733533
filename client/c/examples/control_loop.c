/*
 * control_loop.c: a 1 kHz gravity-compensation loop against a running torqued.
 *
 *   torqued serve --model panda &
 *   ./control_loop [MODEL [SECONDS [INSTANCE [busy]]]]   (defaults: panda 2 $TORQUED_INSTANCE)
 *
 * Each period it reads the "measured" joint positions (here a slow sine), asks
 * torqued for g(q) and would send it to the drives. It keeps the time of every
 * round trip and every deadline missed (the answer arriving after the period
 * ended), and prints their statistics at the end. It waits for each answer by
 * spinning briefly and then yielding its core (TORQUED_POLLING_SPIN); with "busy"
 * it keeps the core for the whole wait (TORQUED_POLLING_BUSY), which is right under
 * a real-time scheduler (chrt -f 80) on a core of its own and wrong on a machine
 * with fewer free cores than busy threads: there the server waits for the core.
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "torqued.h"

#define PERIOD_NS 1000000L
#define MAX_DOF 64

static long long ns_of(const struct timespec *t) { return t->tv_sec * 1000000000LL + t->tv_nsec; }

static int compare(const void *a, const void *b) {
    long long x = *(const long long *)a, y = *(const long long *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    const char *model_name = argc > 1 ? argv[1] : "panda";
    double seconds = argc > 2 ? atof(argv[2]) : 2.0;
    const char *instance = argc > 3 ? argv[3] : NULL; /* NULL: $TORQUED_INSTANCE or "torqued" */
    int busy = argc > 4 && strcmp(argv[4], "busy") == 0;

    torqued_options options = torqued_options_default();
    options.polling = busy ? TORQUED_POLLING_BUSY : TORQUED_POLLING_SPIN;
    options.timeout_ms = 100;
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
    if (nq > MAX_DOF) {
        fprintf(stderr, "model too large for this example\n");
        return 1;
    }
    long periods = (long)(seconds * 1e9 / PERIOD_NS);
    long long *round_trip_ns = calloc(periods > 0 ? periods : 1, sizeof(long long));
    double q[MAX_DOF] = {0}, tau[MAX_DOF];
    if (nq > nv) q[6] = 1.0; /* a free-flyer's quaternion: identity */
    long missed = 0, failed = 0;
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
    for (long k = 0; k < periods; k++) {
        for (size_t i = nq - nv + (nq > nv ? 6 : 0); i < nq; i++) /* the joints' positions */
            q[i] = 0.5 * sin(2.0 * M_PI * 0.5 * k * 1e-3 + (double)i);
        struct timespec start, end;
        clock_gettime(CLOCK_MONOTONIC, &start);
        s = torqued_gravity(model, 1, q, tau);
        clock_gettime(CLOCK_MONOTONIC, &end);
        if (s != TORQUED_OK) {
            failed++;
            fprintf(stderr, "period %ld: %s: %s\n", k, torqued_status_name(s), torqued_last_error(model));
            if (s == TORQUED_SERVER_GONE || s == TORQUED_NO_SERVER) break;
        }
        round_trip_ns[k] = ns_of(&end) - ns_of(&start);
        /* ... send tau to the drives here ... */
        next.tv_nsec += PERIOD_NS;
        while (next.tv_nsec >= 1000000000L) {
            next.tv_nsec -= 1000000000L;
            next.tv_sec++;
        }
        if (ns_of(&end) > ns_of(&next)) {
            missed++;
            next = end; /* late: the next period starts now, not in the past */
        }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
    }
    qsort(round_trip_ns, periods, sizeof(long long), compare);
    printf("model %s (nv %zu), %ld periods of 1 ms: round trip p50 %.1f us, p99 %.1f us, max %.1f us; "
           "%ld deadlines missed, %ld calls failed\n",
           model_name, nv, periods, round_trip_ns[periods / 2] / 1e3,
           round_trip_ns[periods * 99 / 100] / 1e3, round_trip_ns[periods - 1] / 1e3, missed, failed);
    printf("last tau:");
    for (size_t i = 0; i < nv; i++) printf(" %.4f", tau[i]);
    printf(" (N·m)\n");
    free(round_trip_ns);
    torqued_model_close(model);
    torqued_client_close(client);
    return failed ? 1 : 0;
}
