/* Every bad input at the wmr C ABI gets its documented answer: a status code, nothing
 * written, a message in wmr_last_error(); rejected measurements and times give the
 * WMR_REJECTED_* codes, and the controller steps normally afterwards. Run under ASan and
 * UBSan in .ci/run. Prints "N passed, M failed" and exits non-zero on a failure. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "wmr.h"

static int passed, failed;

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

    wmr_controller_free(c);
    wmr_plant_free(p);
    printf("%d passed, %d failed\n", passed, failed);
    return failed != 0;
}
