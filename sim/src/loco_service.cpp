#include "omnidp/sim/loco_service.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "omnidp/robot/loco_api.hpp"

namespace omnidp::sim {

namespace loco = robot::loco;

void LocoServiceOptions::validate() const {
  if (!(stand_height_min_m > 0 && stand_height_min_m <= stand_height_max_m))
    throw std::invalid_argument(
        "loco service: stand_height_min_m must be in (0, stand_height_max_m]");
}

LocoService::LocoService(const LocoServiceOptions& options)
    : options_(options),
      fsm_id_(options.initial_fsm_id),
      stand_height_m_(options.stand_height_max_m) {
  options.validate();
}

std::optional<robot::ApiResponse> LocoService::handle(const robot::ApiRequest& r, int64_t now) {
  ++stats_.requests;
  robot::ApiResponse a;
  a.id = r.id;
  a.api_id = r.api_id;
  auto data = [&a](auto v) { a.data = loco::data_parameter(v); };
  auto number = [&r, &a]() -> std::optional<double> {
    auto v = loco::parse_data_number(r.parameter);
    if (!v) a.code = loco::kErrServerParameter;
    return v;
  };
  switch (r.api_id) {
    case loco::kGetFsmId:
      data(fsm_id_);
      break;
    case loco::kGetBalanceMode:
      data(balance_mode_);
      break;
    case loco::kGetStandHeight:
      data(stand_height_m_);
      break;
    case loco::kGetSwingHeight:
      if (swing_height_m_)
        data(*swing_height_m_);
      else
        a.code = loco::kErrServerNotImplemented;
      break;
    case loco::kSetFsmId:
      if (auto v = number()) {
        const int id = static_cast<int>(*v);
        static constexpr int kKnown[] = {0, 1, 2, 3, 4, 200, 500, 501, 702, 706, 801};
        if (*v != id || std::find(std::begin(kKnown), std::end(kKnown), id) == std::end(kKnown)) {
          a.code = loco::kErrInvalidFsmId;
        } else {
          fsm_id_ = id;
          if (!loco::is_walking_fsm(id)) velocity_until_ns_ = 0;
        }
      }
      break;
    case loco::kSetVelocity: {
      const auto p = loco::parse_velocity_parameter(r.parameter);
      if (!p) {
        a.code = loco::kErrServerParameter;
      } else if (!loco::is_walking_fsm(fsm_id_)) {
        a.code = loco::kErrLocoStateNotAvailable;
      } else {
        velocity_ = p->velocity;
        velocity_until_ns_ = loco::velocity_end_ns(*p, now);
        ++stats_.velocities;
      }
      break;
    }
    case loco::kSetStandHeight:
      if (auto v = number()) {
        stand_height_m_ = std::clamp(*v, options_.stand_height_min_m, options_.stand_height_max_m);
        ++stats_.heights;
      }
      break;
    case loco::kSetBalanceMode:
      if (auto v = number()) {
        if (*v == 0 || *v == 1)
          balance_mode_ = static_cast<int>(*v);
        else
          a.code = loco::kErrServerParameter;
      }
      break;
    case loco::kSetSwingHeight:
      if (auto v = number()) swing_height_m_ = *v;
      break;
    case loco::kSetSpeedMode:
      if (auto v = number()) speed_mode_ = static_cast<int>(*v);
      break;
    default:
      a.code = loco::kErrServerNotImplemented;
      break;
  }
  if (a.code != loco::kOk) ++stats_.refused;
  if (r.noreply) return std::nullopt;
  return a;
}

std::array<double, 3> LocoService::velocity(int64_t now) const {
  if (now >= velocity_until_ns_ || !loco::is_walking_fsm(fsm_id_)) return {0, 0, 0};
  return velocity_;
}

}  // namespace omnidp::sim
