#pragma once

#include <vector>

#include "common/status.h"
#include "core/transition.h"
#include "lcmtypes/ddpgfd_msgs/transition_batch_t.hpp"
#include "lcmtypes/ddpgfd_msgs/transition_t.hpp"

namespace ddpgfd::msgs {

// A transition off the wire into native form, checked: sizes as expected
// (obs_dim, act_dim), every number finite, 1 <= n <= n_step, gamma in
// [0, 1] and gamma_n = gamma^n. An error says what is wrong (the message is
// then dropped and counted). `out`'s vectors are reused.
Status TransitionFromMessage(const ddpgfd_msgs::transition_t& m, int obs_dim, int act_dim, core::Transition* out);

// Every transition of a batch, each checked as above; the first bad one is
// the error ("transition 3: ...").
Status TransitionsFromBatch(const ddpgfd_msgs::transition_batch_t& batch, int obs_dim, int act_dim,
                            std::vector<core::Transition>* out);

// Every value finite (what a message off the wire must show before use).
bool AllFinite(const std::vector<float>& values);

// Native form onto the wire; `shaped_r` rides along (reports, logs).
ddpgfd_msgs::transition_t TransitionToMessage(const core::Transition& t, float shaped_r);

}  // namespace ddpgfd::msgs
