/* Close a scenario's loop through the wmr C ABI: the scenario's own plant (with its
 * disturbances and sensors) measured, the controller stepped, the plant stepped, once per
 * period Ts, for the scenario's duration. Prints the final tick as `wmr run` logs it:
 *
 *     t x y theta v omega tau_r tau_l
 *
 * With a lidar ([sensors.lidar], sensors.perception = "lidar") the loop is closed through the
 * scans too: at each tick the plant's lidar takes a scan, it goes to that tick's step
 * (wmr_controller_step_scan). A goal run ([reference] kind = "goal") ends at the first tick the
 * true position is within the goal's tolerance, as `wmr run` ends it.
 *
 * Usage: paper_loop [SHIPPED_NAME | FILE.toml] [LAW]      (default: paper, its own law)
 * See docs/embedding.md. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wmr.h"

/* Read a whole file; NULL on failure. */
static char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *buf = NULL;
    size_t cap = 0, n = 0;
    for (;;) {
        if (n == cap) {
            cap = cap ? 2 * cap : 4096;
            char *b = realloc(buf, cap);
            if (!b) { free(buf); fclose(f); return NULL; }
            buf = b;
        }
        size_t got = fread(buf + n, 1, cap - n, f);
        n += got;
        if (got == 0) break;
    }
    fclose(f);
    *len = n;
    return buf;
}

#define CHECK(call)                                                                    \
    do {                                                                               \
        wmr_status s_ = (call);                                                        \
        if (s_ != WMR_OK) {                                                            \
            fprintf(stderr, "%s: %s: %s\n", #call, wmr_status_name(s_), wmr_last_error()); \
            goto done;                                                                 \
        }                                                                              \
    } while (0)

int main(int argc, char **argv) {
    const char *scenario = argc > 1 ? argv[1] : "paper";
    const char *law = argc > 2 ? argv[2] : NULL;
    int rc = 1;
    wmr_controller *c = NULL;
    wmr_plant *p = NULL;
    char *text = NULL;
    size_t n_text = 0;
    size_t len = strlen(scenario);
    if (len > 5 && strcmp(scenario + len - 5, ".toml") == 0) {
        text = read_file(scenario, &n_text);
        if (!text) { perror(scenario); return 1; }
        CHECK(wmr_controller_new_from_toml(text, n_text, law, &c));
        CHECK(wmr_plant_new_from_toml(text, n_text, &p));
    } else {
        CHECK(wmr_controller_new_from_name(scenario, law, &c));
        CHECK(wmr_plant_new_from_name(scenario, &p));
    }
    double ts = 0.0;
    uint64_t n = 0;
    CHECK(wmr_plant_clock(p, NULL, &ts, &n));
    /* does the plant have a lidar, does the controller go to a goal? */
    wmr_scan scan;
    bool scanned = false, lidar = true, goal = true;
    uint64_t scans = 0;
    wmr_status ls = wmr_plant_scan(p, &scan, &scanned);
    if (ls == WMR_ERR_NO_LIDAR) lidar = false; else CHECK(ls);
    double gx = 0.0, gy = 0.0, tol = 0.0, state[WMR_MEASUREMENT_LEN];
    wmr_status gs = wmr_controller_goal(c, &gx, &gy, NULL, &tol);
    if (gs == WMR_ERR_NOT_A_GOAL_CONTROLLER) goal = false; else CHECK(gs);
    double m[WMR_MEASUREMENT_LEN], tau[WMR_TORQUES_LEN], t = 0.0;
    for (uint64_t k = 0; k <= n; k++) {
        t = (double)k * ts;                             /* the clock is k Ts, never a sum */
        CHECK(wmr_plant_measure(p, m, WMR_MEASUREMENT_LEN));    /* 1. measure at t_k */
        if (lidar) CHECK(wmr_plant_scan(p, &scan, &scanned));   /*    and scan, when one is due */
        if (lidar && scanned) {                                 /* 2. step, with the scan */
            CHECK(wmr_controller_step_scan(c, t, m, WMR_MEASUREMENT_LEN, &scan, tau, WMR_TORQUES_LEN));
            scans++;
        } else {
            CHECK(wmr_controller_step(c, t, m, WMR_MEASUREMENT_LEN, tau, WMR_TORQUES_LEN));
        }
        if (goal) { /* `wmr run` stops at the tick the true position reaches the goal */
            CHECK(wmr_plant_state(p, state, WMR_MEASUREMENT_LEN));
            if (hypot(state[0] - gx, state[1] - gy) <= tol) break;
        }
        if (k < n) CHECK(wmr_plant_step(p, tau, WMR_TORQUES_LEN)); /* 3. hold tau to t_k+1 */
    }
    if (lidar) fprintf(stderr, "scans %llu\n", (unsigned long long)scans);
    printf("t x y theta v omega tau_r tau_l\n");
    printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", t, m[0], m[1], m[2], m[3], m[4], tau[0], tau[1]);
    wmr_diagnostics d;
    CHECK(wmr_controller_diagnostics(c, &d));
    fprintf(stderr, "steps %llu, clearance %g m, eso_f_v %g m/s^2\n", (unsigned long long)d.steps, d.clearance,
            d.eso_f_v);
    rc = 0;
done:
    wmr_controller_free(c);
    wmr_plant_free(p);
    free(text);
    return rc;
}
