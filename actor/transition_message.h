#pragma once

#include <string>

#include "lcmtypes/ddpgfd_msgs/transition_t.hpp"
#include "replay_server/transition.h"

namespace ddpgfd::actor {

// A transition off the wire into native form, checked: sizes as expected
// (obs_dim, act_dim), every number finite, n >= 1 and gamma_n in [0, 1].
// Returns "" or what is wrong (the message is then dropped and counted).
std::string TransitionFromMessage(const ddpgfd_msgs::transition_t& m, int obs_dim, int act_dim,
                                  replay::Transition* out);

// Native form onto the wire; `shaped_r` rides along (reports, logs).
ddpgfd_msgs::transition_t TransitionToMessage(const replay::Transition& t, float shaped_r);

}  // namespace ddpgfd::actor
