#pragma once

#include "palpa/core/servo_sample.h"

namespace palpa::haptics {

// The sample and its enums live in core, where the session store can read them too.
using core::kMaxHands;
using core::ServoSample;
using core::ToolState;
using core::toolStateName;
using enum core::ToolEvent;
using enum core::SafetyEvent;
using core::SafetyEvent;
using core::ToolEvent;

}  // namespace palpa::haptics
