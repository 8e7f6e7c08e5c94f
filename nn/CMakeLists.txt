find_package(Eigen3 3.4 REQUIRED NO_MODULE)
ddpgfd_add_library(nn SOURCES mlp.cc adam.cc param_file.cc DEPS Eigen3::Eigen)
