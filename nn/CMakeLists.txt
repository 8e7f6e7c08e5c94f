find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# OpenMP lets Eigen's products use several threads (nn::SetComputeThreads).
# PUBLIC: every translation unit that instantiates Eigen products must agree.
find_package(OpenMP REQUIRED COMPONENTS CXX)
ddpgfd_add_library(nn SOURCES mlp.cc adam.cc param_file.cc compute_runtime.cc
                   DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
