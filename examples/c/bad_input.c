/* Every bad input at the wmr C ABI gets its documented answer: a status code, nothing
 * written, a message in wmr_last_error(); rejected measurements and times give the
 * WMR_REJECTED_* codes, and the controller steps normally afterwards. Run under ASan and
 * UBSan in .ci/run. Prints "N passed, M failed" and exits non-zero on a failure. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wmr.h"

static int passed, failed;

#define WMR_PI 3.14159265358979323846

#define EXPECT(cond)                                                            \
    do {                                                                        \
        if (cond) {                                                             \
            passed++;                                                           \
        } else {                                                                \
            failed++;                                                           \
            fprintf(stderr, "%s:%d: FAILED: %s (last error: %s)\n", __FILE__, __LINE__, #cond, \
                    wmr_last_error());                                          \
        }                                                                       \
    } while (0)

#define EXPECT_STATUS(call, want) EXPECT((call) == (want))

static int has(const char *hay, const char *needle) { return strstr(hay, needle) != NULL; }

/* Field by field (a memcmp would compare the struct's padding too). */
static int same_diagnostics(const wmr_diagnostics *a, const wmr_diagnostics *b) {
    int same = a->status == b->status && a->steps == b->steps && a->t == b->t && a->ref_x == b->ref_x &&
               a->ref_y == b->ref_y && a->ref_heading == b->ref_heading && a->v_r == b->v_r &&
               a->omega_r == b->omega_r && a->tau_r == b->tau_r && a->tau_l == b->tau_l && a->eso_v == b->eso_v &&
               a->eso_omega == b->eso_omega && a->eso_f_v == b->eso_f_v && a->eso_f_omega == b->eso_f_omega &&
               a->potential == b->potential && a->saturated == b->saturated &&
               a->known_obstacles == b->known_obstacles;
    for (int i = 0; i < 5; i++) same = same && a->measurement[i] == b->measurement[i];
    return same;
}

int main(void) {
    wmr_controller *c = NULL;
    wmr_plant *p = NULL;
    EXPECT(strcmp(wmr_last_error(), "") == 0);
    EXPECT(strlen(wmr_version()) > 0);

    /* ---- construction ---- */
    EXPECT_STATUS(wmr_controller_new_from_name(NULL, NULL, &c), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_new_from_name("paper", NULL, NULL), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_new_from_name("papr", NULL, &c), WMR_ERR_SCENARIO);
    EXPECT(has(wmr_last_error(), "paper") && c == NULL);
    EXPECT_STATUS(wmr_controller_new_from_name("paper", "no-such-law", &c), WMR_ERR_LAW);
    EXPECT(c == NULL);
    EXPECT_STATUS(wmr_controller_new_from_toml(NULL, 3, NULL, &c), WMR_ERR_NULL_ARGUMENT);
    const char bad_utf8[] = {'a', (char)0xff, 'b'};
    EXPECT_STATUS(wmr_controller_new_from_toml(bad_utf8, sizeof bad_utf8, NULL, &c), WMR_ERR_UTF8);
    const char *bad = "[robot]\nmass = -1.0\n";
    EXPECT_STATUS(wmr_controller_new_from_toml(bad, strlen(bad), NULL, &c), WMR_ERR_SCENARIO);
    EXPECT(has(wmr_last_error(), "mass") && c == NULL);
    EXPECT_STATUS(wmr_plant_new_from_toml(bad, strlen(bad), &p), WMR_ERR_SCENARIO);
    EXPECT_STATUS(wmr_plant_new_from_name(NULL, &p), WMR_ERR_NULL_ARGUMENT);
    EXPECT(p == NULL);
    /* a valid text, its length honoured (no NUL needed) */
    const char *good = "name = \"mini\"\n[simulation]\nduration = 1.0\nXXXX";
    EXPECT_STATUS(wmr_controller_new_from_toml(good, strlen(good) - 4, "pd", &c), WMR_OK);
    wmr_controller_free(c);
    c = NULL;
    wmr_controller_free(NULL); /* accepted */
    wmr_plant_free(NULL);

    EXPECT_STATUS(wmr_controller_new_from_name("paper", NULL, &c), WMR_OK);
    EXPECT_STATUS(wmr_plant_new_from_name("paper", &p), WMR_OK);
    double ts = 0.0;
    EXPECT_STATUS(wmr_controller_period(c, &ts), WMR_OK);
    EXPECT(ts == 1e-3);
    EXPECT_STATUS(wmr_controller_period(c, NULL), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_period(NULL, &ts), WMR_ERR_NULL_ARGUMENT);

    /* ---- step: call errors write nothing ---- */
    double m[5], tau[2] = {42.0, 42.0};
    EXPECT_STATUS(wmr_plant_measure(p, m, 4), WMR_ERR_LENGTH);
    EXPECT_STATUS(wmr_plant_measure(p, NULL, 5), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_plant_measure(NULL, m, 5), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_plant_measure(p, m, 5), WMR_OK);
    EXPECT_STATUS(wmr_controller_step(NULL, 0.0, m, 5, tau, 2), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_step(c, 0.0, NULL, 5, tau, 2), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 5, NULL, 2), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 4, tau, 2), WMR_ERR_LENGTH);
    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 5, tau, 3), WMR_ERR_LENGTH);
    EXPECT(has(wmr_last_error(), "torques_len"));
    EXPECT(tau[0] == 42.0 && tau[1] == 42.0);

    /* ---- rejected inputs: nothing written, the documented code ---- */
    double nan_m[5] = {m[0], NAN, m[2], m[3], m[4]};
    double inf_m[5] = {m[0], m[1], m[2], INFINITY, m[4]};
    EXPECT_STATUS(wmr_controller_step(c, 0.0, nan_m, 5, tau, 2), WMR_REJECTED_NON_FINITE_MEASUREMENT);
    EXPECT_STATUS(wmr_controller_step(c, NAN, m, 5, tau, 2), WMR_REJECTED_NON_FINITE_TIME);
    EXPECT_STATUS(wmr_controller_step(c, -INFINITY, m, 5, tau, 2), WMR_REJECTED_NON_FINITE_TIME);
    EXPECT(tau[0] == 42.0 && tau[1] == 42.0);
    wmr_diagnostics d;
    memset(&d, 0, sizeof d);
    EXPECT_STATUS(wmr_controller_diagnostics(c, &d), WMR_OK);
    EXPECT(d.status == WMR_REJECTED_NON_FINITE_TIME && d.steps == 0);
    EXPECT_STATUS(wmr_controller_diagnostics(c, NULL), WMR_ERR_NULL_ARGUMENT);

    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 5, tau, 2), WMR_OK);
    double first[2] = {tau[0], tau[1]};
    EXPECT(tau[0] != 42.0 && isfinite(tau[0]) && isfinite(tau[1]));
    tau[0] = tau[1] = 42.0;
    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 5, tau, 2), WMR_REJECTED_TIME_NOT_INCREASING);
    EXPECT_STATUS(wmr_controller_step(c, -ts, m, 5, tau, 2), WMR_REJECTED_TIME_NOT_INCREASING);
    EXPECT(has(wmr_last_error(), "not later"));
    EXPECT_STATUS(wmr_controller_step(c, ts, inf_m, 5, tau, 2), WMR_REJECTED_NON_FINITE_MEASUREMENT);
    EXPECT_STATUS(wmr_controller_step(c, 3 * ts, m, 5, tau, 2), WMR_REJECTED_TIME_SKIPPED);
    EXPECT(tau[0] == 42.0 && tau[1] == 42.0);
    EXPECT_STATUS(wmr_controller_step(c, 4 * ts, m, 5, tau, 2), WMR_OK); /* resynchronized */
    EXPECT_STATUS(wmr_controller_diagnostics(c, &d), WMR_OK);
    EXPECT(d.status == WMR_OK && d.steps == 2 && d.t == 4 * ts && d.measurement[0] == m[0]);
    EXPECT(d.tau_r == tau[0] && d.tau_l == tau[1] && d.clearance > 0.0 && isfinite(d.clearance) && d.known_obstacles >= 1);
    double huge[5] = {m[0], m[1], m[2], 1.7976931348623157e308, 1.7976931348623157e308};
    EXPECT_STATUS(wmr_controller_step(c, 5 * ts, huge, 5, tau, 2), WMR_REJECTED_NON_FINITE_COMMAND);
    EXPECT_STATUS(wmr_controller_reset(c), WMR_OK);
    EXPECT_STATUS(wmr_controller_reset(NULL), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_controller_diagnostics(c, &d), WMR_OK);
    EXPECT(d.status == WMR_NOT_STARTED);
    EXPECT_STATUS(wmr_controller_step(c, 0.0, m, 5, tau, 2), WMR_OK);
    EXPECT(tau[0] == first[0] && tau[1] == first[1]); /* reset restarts exactly */

    /* ---- plant ---- */
    double bad_tau[2] = {NAN, 0.0};
    double t0 = -1.0;
    EXPECT_STATUS(wmr_plant_step(p, bad_tau, 2), WMR_ERR_NON_FINITE_TORQUE);
    EXPECT_STATUS(wmr_plant_step(p, tau, 1), WMR_ERR_LENGTH);
    EXPECT_STATUS(wmr_plant_step(NULL, tau, 2), WMR_ERR_NULL_ARGUMENT);
    EXPECT_STATUS(wmr_plant_clock(p, &t0, NULL, NULL), WMR_OK);
    EXPECT(t0 == 0.0);
    EXPECT_STATUS(wmr_plant_step(p, tau, 2), WMR_OK);
    EXPECT_STATUS(wmr_plant_clock(p, &t0, NULL, NULL), WMR_OK);
    EXPECT(t0 == ts);
    double s[5];
    EXPECT_STATUS(wmr_plant_state(p, s, 6), WMR_ERR_LENGTH);
    EXPECT_STATUS(wmr_plant_reset(p), WMR_OK);
    EXPECT_STATUS(wmr_plant_state(p, s, 5), WMR_OK);
    EXPECT(s[0] == m[0] && s[1] == m[1]);
    EXPECT_STATUS(wmr_plant_clock(NULL, &t0, NULL, NULL), WMR_ERR_NULL_ARGUMENT);

    EXPECT(strcmp(wmr_status_name(WMR_REJECTED_TIME_SKIPPED), "WMR_REJECTED_TIME_SKIPPED") == 0);
    EXPECT(strcmp(wmr_status_name(12345), "WMR_UNKNOWN_STATUS") == 0);

    /* ---- scans and goals: a refused scan is its WMR_ERR_SCAN_* code, nothing written, the
     * controller untouched (its diagnostics the same, field by field) ---- */
    EXPECT_STATUS(wmr_plant_scan(p, NULL, NULL), WMR_ERR_NULL_ARGUMENT);
    wmr_scan sc;
    bool taken = true;
    EXPECT_STATUS(wmr_plant_scan(p, &sc, &taken), WMR_ERR_NO_LIDAR); /* paper has no lidar */
    EXPECT_STATUS(wmr_controller_set_goal(c, 1.0, 2.0, NAN), WMR_ERR_NOT_A_GOAL_CONTROLLER);
    EXPECT(has(wmr_last_error(), "kind = \"goal\""));
    wmr_controller_free(c);
    wmr_plant_free(p);
    c = NULL;
    p = NULL;
    const char *lidar_toml = "name = \"lidar\"\n[simulation]\nduration = 1.0\n"
                             "[sensors]\nperception = \"lidar\"\n"
                             "[sensors.lidar]\nfov_deg = 180.0\nbeams = 181\nrate = 20.0\n"
                             "[reference]\nkind = \"goal\"\ngoal = [3.0, 3.0]\ntolerance = 0.1\nspeed_limit = 0.5\n"
                             "[[obstacles]]\nkind = \"circle\"\ncenter = [2.0, 2.5]\nradius = 0.3\n";
    EXPECT_STATUS(wmr_controller_new_from_toml(lidar_toml, strlen(lidar_toml), NULL, &c), WMR_OK);
    EXPECT_STATUS(wmr_plant_new_from_toml(lidar_toml, strlen(lidar_toml), &p), WMR_OK);
    if (c && p) {
        double gx = 0, gy = 0, gh = 0, gt = 0;
        EXPECT_STATUS(wmr_controller_goal(c, &gx, &gy, &gh, &gt), WMR_OK);
        EXPECT(gx == 3.0 && gy == 3.0 && isnan(gh) && gt == 0.1);
        EXPECT_STATUS(wmr_plant_measure(p, m, 5), WMR_OK);
        EXPECT_STATUS(wmr_plant_scan(p, &sc, &taken), WMR_OK);
        EXPECT(taken && sc.ranges_len == 181 && sc.time == 0.0);
        int hits = 0;
        for (size_t i = 0; i < sc.ranges_len; i++) hits += isfinite(sc.ranges[i]) ? 1 : 0;
        EXPECT(hits > 0); /* the circle is seen */
        EXPECT_STATUS(wmr_controller_step_scan(c, 0.0, m, 5, &sc, tau, 2), WMR_OK);
        EXPECT_STATUS(wmr_plant_step(p, tau, 2), WMR_OK);
        EXPECT_STATUS(wmr_plant_measure(p, m, 5), WMR_OK);
        EXPECT_STATUS(wmr_plant_scan(p, &sc, &taken), WMR_OK);
        EXPECT(!taken); /* the next scan is due at 0.05 s */
        wmr_diagnostics before, after;
        EXPECT_STATUS(wmr_controller_diagnostics(c, &before), WMR_OK);
        float ranges[181];
        for (int i = 0; i < 181; i++) ranges[i] = INFINITY;
        ranges[3] = NAN;
        ranges[4] = -INFINITY; /* REP 117: both allowed */
        wmr_scan good = {.time = ts, .angle_min = -WMR_PI / 2, .angle_max = WMR_PI / 2, .angle_increment = WMR_PI / 180,
                         .range_min = 0.1, .range_max = 30.0, .mount = {0.0, 0.0, 0.0}, .ranges = ranges,
                         .ranges_len = 181};
        wmr_scan bad;
        tau[0] = tau[1] = 42.0;
#define REFUSED(field_assignments, code)                                                   \
    do {                                                                                   \
        bad = good;                                                                        \
        field_assignments;                                                                 \
        EXPECT_STATUS(wmr_controller_step_scan(c, ts, m, 5, &bad, tau, 2), code);         \
        EXPECT(tau[0] == 42.0 && tau[1] == 42.0);                                          \
        EXPECT_STATUS(wmr_controller_diagnostics(c, &after), WMR_OK);                      \
        EXPECT(same_diagnostics(&before, &after));                                         \
    } while (0)
        REFUSED(bad.ranges_len = 180, WMR_ERR_SCAN_LENGTH_MISMATCH);
        REFUSED(bad.angle_max = WMR_PI, WMR_ERR_SCAN_LENGTH_MISMATCH);
        REFUSED((bad.ranges_len = 0, bad.angle_max = bad.angle_min - bad.angle_increment), WMR_ERR_SCAN_EMPTY);
        REFUSED(bad.time = 2 * ts, WMR_ERR_SCAN_FROM_THE_FUTURE);
        REFUSED(bad.time = NAN, WMR_ERR_SCAN_NON_FINITE_GEOMETRY);
        REFUSED(bad.angle_increment = 0.0, WMR_ERR_SCAN_BAD_ANGLES);
        REFUSED(bad.range_min = 40.0, WMR_ERR_SCAN_BAD_RANGE_LIMITS);
        REFUSED(bad.ranges = NULL, WMR_ERR_NULL_ARGUMENT);
        ranges[7] = -1.0f;
        REFUSED((void)0, WMR_ERR_SCAN_NEGATIVE_RANGE);
        EXPECT(has(wmr_last_error(), "beam 7"));
        ranges[7] = 2.0f;
        EXPECT_STATUS(wmr_controller_step_scan(c, ts, m, 5, NULL, tau, 2), WMR_ERR_NULL_ARGUMENT);
        EXPECT(strcmp(wmr_status_name(WMR_ERR_SCAN_FROM_THE_FUTURE), "WMR_ERR_SCAN_FROM_THE_FUTURE") == 0);
        EXPECT_STATUS(wmr_controller_step_scan(c, ts, m, 5, &good, tau, 2), WMR_OK);
        EXPECT(tau[0] != 42.0);
        /* goals */
        EXPECT_STATUS(wmr_controller_set_goal(NULL, 1.0, 1.0, 0.0), WMR_ERR_NULL_ARGUMENT);
        EXPECT_STATUS(wmr_controller_set_goal(c, INFINITY, 1.0, 0.0), WMR_ERR_NON_FINITE_GOAL);
        EXPECT_STATUS(wmr_controller_set_goal(c, 1.0, 1.0, INFINITY), WMR_ERR_NON_FINITE_GOAL);
        EXPECT_STATUS(wmr_controller_set_goal(c, -2.0, 4.0, 0.5), WMR_OK);
        EXPECT_STATUS(wmr_controller_goal(c, &gx, &gy, &gh, NULL), WMR_OK);
        EXPECT(gx == -2.0 && gy == 4.0 && gh == 0.5);
    }

    wmr_controller_free(c);
    wmr_plant_free(p);
    printf("%d passed, %d failed\n", passed, failed);
    return failed != 0;
}
