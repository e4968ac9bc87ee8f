// A RAII wrapper of the wmr C ABI shaped like a ros2_control controller plugin: the handle is
// made in configure (the constructor), stepped in update(time, period), freed in cleanup or
// the destructor. update reads the state interfaces (wheel positions and velocities, the
// robot's pose from localization and, when the hardware exports them, its body velocities)
// and writes the command interfaces (wheel efforts). See docs/embedding.md.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "wmr.h"

namespace wmr {

/// A failed wmr call: the status and wmr_last_error()'s message.
class Error : public std::runtime_error {
 public:
  Error(wmr_status status, const std::string& what)
      : std::runtime_error(what + ": " + wmr_status_name(status) + ": " + wmr_last_error()), status_(status) {}
  wmr_status status() const { return status_; }

 private:
  wmr_status status_;
};

/// ros2_control's controller_interface::return_type.
enum class return_type { OK, ERROR };

/// What the hardware exports (state interfaces), SI units.
struct StateInterfaces {
  double right_wheel_position = 0.0;  ///< rad
  double right_wheel_velocity = 0.0;  ///< rad/s
  double left_wheel_position = 0.0;   ///< rad
  double left_wheel_velocity = 0.0;   ///< rad/s
  double x = 0.0, y = 0.0, theta = 0.0;  ///< pose of P0 from localization: m, m, rad
  bool has_body_velocity = false;     ///< the hardware exports v and omega (an estimator's)
  double v = 0.0, omega = 0.0;        ///< m/s, rad/s (read only when has_body_velocity)
};

/// What the controller writes (command interfaces).
struct CommandInterfaces {
  double right_wheel_effort = 0.0;  ///< N m
  double left_wheel_effort = 0.0;   ///< N m
};

/// The scenario's controller as a ros2_control-style plugin.
class TrackingController {
 public:
  /// on_configure: the controller of a shipped scenario (or a TOML file's text with
  /// `from_toml`) and an optional law preset. Throws wmr::Error.
  explicit TrackingController(const std::string& scenario, const char* law = nullptr) {
    check(wmr_controller_new_from_name(scenario.c_str(), law, &handle_), "wmr_controller_new_from_name");
    init();
  }
  static TrackingController from_toml(const std::string& toml, const char* law = nullptr) {
    return TrackingController(toml, law, 0);
  }
  ~TrackingController() { cleanup(); }
  TrackingController(const TrackingController&) = delete;
  TrackingController& operator=(const TrackingController&) = delete;
  TrackingController(TrackingController&& o) noexcept { *this = std::move(o); }
  TrackingController& operator=(TrackingController&& o) noexcept {
    if (this != &o) {
      cleanup();
      handle_ = std::exchange(o.handle_, nullptr);
      period_ = o.period_;
      half_track_ = o.half_track_;
      wheel_radius_ = o.wheel_radius_;
      state_ = o.state_;
      command_ = o.command_;
      last_status_ = o.last_status_;
    }
    return *this;
  }

  /// on_cleanup: free the handle now. Afterwards (and on a moved-from object) update()
  /// returns ERROR with zero efforts: a controller used after free is refused, never
  /// dereferenced.
  void cleanup() noexcept {
    wmr_controller_free(handle_);
    handle_ = nullptr;
  }

  /// update(time, period): read the state interfaces, step, write the efforts. `time` (s) is
  /// the controller manager's clock, `period` (s) the time since the last update. Returns ERROR
  /// (zero efforts) after cleanup, or when the step is rejected (status() says why; see
  /// docs/embedding.md). Never throws.
  return_type update(double time, double period) noexcept {
    (void)period;  // the controller checks the times themselves (increasing, <= 1.5 Ts apart)
    command_ = CommandInterfaces{};
    if (handle_ == nullptr) {
      last_status_ = WMR_ERR_NULL_ARGUMENT;
      return return_type::ERROR;
    }
    const StateInterfaces& s = state_;
    double v = s.v, omega = s.omega;
    if (!s.has_body_velocity) {  // odometry from the wheel rates and the nominal geometry
      v = wheel_radius_ * (s.right_wheel_velocity + s.left_wheel_velocity) / 2.0;
      omega = wheel_radius_ * (s.right_wheel_velocity - s.left_wheel_velocity) / (2.0 * half_track_);
    }
    const double m[WMR_MEASUREMENT_LEN] = {s.x, s.y, s.theta, v, omega};
    double tau[WMR_TORQUES_LEN];
    last_status_ = wmr_controller_step(handle_, time, m, WMR_MEASUREMENT_LEN, tau, WMR_TORQUES_LEN);
    if (last_status_ != WMR_OK) return return_type::ERROR;  // efforts stay zero: the safe output
    command_.right_wheel_effort = tau[0];
    command_.left_wheel_effort = tau[1];
    return return_type::OK;
  }

  StateInterfaces& state() { return state_; }
  const CommandInterfaces& command() const { return command_; }
  /// The status of the last update (WMR_OK, WMR_REJECTED_*, WMR_ERR_NULL_ARGUMENT after cleanup).
  wmr_status status() const { return last_status_; }
  double period() const { return period_; }
  double half_track() const { return half_track_; }
  double wheel_radius() const { return wheel_radius_; }
  bool configured() const { return handle_ != nullptr; }
  /// Diagnostics of the last accepted step. Throws wmr::Error after cleanup.
  wmr_diagnostics diagnostics() const {
    wmr_diagnostics d;
    check(wmr_controller_diagnostics(handle_, &d), "wmr_controller_diagnostics");
    return d;
  }
  void reset() { check(wmr_controller_reset(handle_), "wmr_controller_reset"); }

 private:
  TrackingController(const std::string& toml, const char* law, int) {
    check(wmr_controller_new_from_toml(toml.data(), toml.size(), law, &handle_), "wmr_controller_new_from_toml");
    init();
  }
  void init() {
    check(wmr_controller_period(handle_, &period_), "wmr_controller_period");
    check(wmr_controller_geometry(handle_, &half_track_, &wheel_radius_), "wmr_controller_geometry");
  }
  static void check(wmr_status s, const char* what) {
    if (s != WMR_OK) throw Error(s, what);
  }

  wmr_controller* handle_ = nullptr;
  double period_ = 0.0, half_track_ = 0.0, wheel_radius_ = 0.0;
  StateInterfaces state_;
  CommandInterfaces command_;
  wmr_status last_status_ = WMR_NOT_STARTED;
};

}  // namespace wmr
