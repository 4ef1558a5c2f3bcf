// Numbers every module uses, defined once.
#pragma once

#include <limits>

namespace reyes {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kTwoPi = 2.0f * kPi;
constexpr float kInvPi = 1.0f / kPi;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

}  // namespace reyes
