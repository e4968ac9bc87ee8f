// A controller manager's loop in miniature: the fake hardware is the scenario's own plant
// (through the C ABI), the plugin is wmr::TrackingController. Prints the final tick as
// `wmr run` logs it (t x y theta v omega tau_r tau_l), then runs the plugin's bad-input checks.
//
// Usage: paper_plugin [SHIPPED_NAME] [--wheel-odometry]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "wmr_controller.hpp"

namespace {
int failures = 0, passes = 0;
void expect(bool ok, const char* what) {
  if (ok) {
    passes++;
  } else {
    failures++;
    std::fprintf(stderr, "FAILED: %s\n", what);
  }
}

struct PlantDeleter {
  void operator()(wmr_plant* p) const { wmr_plant_free(p); }
};

void must(wmr_status s, const char* what) {
  if (s != WMR_OK) throw wmr::Error(s, what);
}

void bad_input_checks() {
  try {
    wmr::TrackingController bad("no-such-scenario");
    expect(false, "an unknown scenario throws");
  } catch (const wmr::Error& e) {
    expect(e.status() == WMR_ERR_SCENARIO && std::strstr(e.what(), "paper"), "an unknown scenario throws");
  }
  wmr::TrackingController c("paper");
  c.state().x = 1.0;
  c.state().has_body_velocity = true;
  c.state().v = NAN;
  expect(c.update(0.0, 0.0) == wmr::return_type::ERROR && c.status() == WMR_REJECTED_NON_FINITE_MEASUREMENT &&
             c.command().right_wheel_effort == 0.0,
         "a NaN measurement gives ERROR and zero effort");
  c.state().v = 0.3;
  expect(c.update(0.0, 0.0) == wmr::return_type::OK, "a good update");
  expect(c.update(0.0, 0.001) == wmr::return_type::ERROR && c.status() == WMR_REJECTED_TIME_NOT_INCREASING,
         "time not increasing");
  expect(c.update(0.5, 0.5) == wmr::return_type::ERROR && c.status() == WMR_REJECTED_TIME_SKIPPED,
         "a skipped time");
  wmr::TrackingController moved = std::move(c);
  expect(!c.configured() && c.update(1.0, 0.001) == wmr::return_type::ERROR &&
             c.status() == WMR_ERR_NULL_ARGUMENT && c.command().left_wheel_effort == 0.0,
         "a moved-from controller refuses update");
  expect(moved.update(0.501, 0.001) == wmr::return_type::OK, "the moved-to controller runs");
  moved.cleanup();
  expect(moved.update(0.502, 0.001) == wmr::return_type::ERROR && moved.status() == WMR_ERR_NULL_ARGUMENT,
         "use after cleanup (free) is refused");
  try {
    moved.diagnostics();
    expect(false, "diagnostics after cleanup throws");
  } catch (const wmr::Error& e) {
    expect(e.status() == WMR_ERR_NULL_ARGUMENT, "diagnostics after cleanup throws");
  }
  moved.cleanup();  // twice is fine
}
}  // namespace

int main(int argc, char** argv) {
  std::string name = "paper";
  bool wheel_odometry = false;
  for (int i = 1; i < argc; i++) {
    if (std::strcmp(argv[i], "--wheel-odometry") == 0) {
      wheel_odometry = true;
    } else {
      name = argv[i];
    }
  }
  try {
    wmr::TrackingController controller(name);  // configure
    wmr_plant* raw = nullptr;
    must(wmr_plant_new_from_name(name.c_str(), &raw), "wmr_plant_new_from_name");
    std::unique_ptr<wmr_plant, PlantDeleter> plant(raw);
    double ts = 0.0;
    uint64_t n = 0;
    must(wmr_plant_clock(plant.get(), nullptr, &ts, &n), "wmr_plant_clock");
    const double b = controller.half_track(), r = controller.wheel_radius();
    double m[WMR_MEASUREMENT_LEN] = {0}, t = 0.0, tau[2] = {0, 0};
    for (uint64_t k = 0; k <= n; k++) {
      t = static_cast<double>(k) * ts;
      // the hardware's read(): the plant's sensors into the state interfaces
      must(wmr_plant_measure(plant.get(), m, WMR_MEASUREMENT_LEN), "wmr_plant_measure");
      wmr::StateInterfaces& s = controller.state();
      s.x = m[0];
      s.y = m[1];
      s.theta = m[2];
      s.right_wheel_velocity = (m[3] + b * m[4]) / r;
      s.left_wheel_velocity = (m[3] - b * m[4]) / r;
      s.right_wheel_position += s.right_wheel_velocity * ts;
      s.left_wheel_position += s.left_wheel_velocity * ts;
      s.has_body_velocity = !wheel_odometry;
      s.v = m[3];
      s.omega = m[4];
      if (controller.update(t, ts) != wmr::return_type::OK) {
        std::fprintf(stderr, "update at t=%g: %s: %s\n", t, wmr_status_name(controller.status()), wmr_last_error());
        return 1;
      }
      // the hardware's write(): the efforts to the plant
      tau[0] = controller.command().right_wheel_effort;
      tau[1] = controller.command().left_wheel_effort;
      if (k < n) must(wmr_plant_step(plant.get(), tau, WMR_TORQUES_LEN), "wmr_plant_step");
    }
    std::printf("t x y theta v omega tau_r tau_l\n");
    std::printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", t, m[0], m[1], m[2], m[3], m[4], tau[0], tau[1]);
  } catch (const wmr::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  bad_input_checks();
  std::fprintf(stderr, "%d passed, %d failed\n", passes, failures);
  return failures != 0;
}
