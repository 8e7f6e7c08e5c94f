# Pure data shared by every process: transition, batch, episode, n-step
# builder, observation normaliser, policy. No LCM, DDS or MuJoCo.
ddpgfd_add_library(core SOURCES action_noise.cc transition.cc nstep.cc observation_normalizer.cc policy.cc DEPS ddpgfd::nn ddpgfd::common)
