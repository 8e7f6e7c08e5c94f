find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# OpenMP lets Eigen's products use several threads (nn::SetComputeThreads).
# PUBLIC: every translation unit that instantiates Eigen products must agree.
find_package(OpenMP REQUIRED COMPONENTS CXX)

# The kernels, once per x86-64 level (nn/isa_kernels.h): each copy compiled
# with its level's -march (not DDPGFD_NATIVE's), then its inline symbols
# renamed so that no copy's code can stand in for another's.
set(DDPGFD_ISA_LEVELS x86-64 x86-64-v2 x86-64-v3 x86-64-v4)
set(isa_objects)
foreach(level IN LISTS DDPGFD_ISA_LEVELS)
  string(REPLACE "-" "_" ns "isa_${level}")
  add_library(nn_kernels_${ns} OBJECT kernels/isa_kernels_variant.cc)
  target_compile_options(nn_kernels_${ns} PRIVATE -march=${level} -mtune=generic ${DDPGFD_WARNINGS}
                         $<$<BOOL:${DDPGFD_WERROR}>:-Werror>)
  target_compile_definitions(nn_kernels_${ns} PRIVATE DDPGFD_ISA_NS=${ns} DDPGFD_ISA_NAME="${level}")
  target_include_directories(nn_kernels_${ns} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(nn_kernels_${ns} PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)
  set(private_object ${CMAKE_CURRENT_BINARY_DIR}/nn_kernels_${ns}.o)
  add_custom_command(OUTPUT ${private_object}
                     COMMAND ${PROJECT_SOURCE_DIR}/cmake/privatize_inline_symbols.sh
                             $<TARGET_OBJECTS:nn_kernels_${ns}> ${private_object} ddpgfd_${ns}_
                     DEPENDS nn_kernels_${ns} $<TARGET_OBJECTS:nn_kernels_${ns}>
                             ${PROJECT_SOURCE_DIR}/cmake/privatize_inline_symbols.sh
                     COMMENT "Keeping the ${level} kernels' inline code to themselves"
                     VERBATIM COMMAND_EXPAND_LISTS)
  set_source_files_properties(${private_object} PROPERTIES EXTERNAL_OBJECT TRUE GENERATED TRUE)
  list(APPEND isa_objects ${private_object})
endforeach()

ddpgfd_add_library(nn SOURCES mlp.cc adam.cc param_file.cc compute_runtime.cc compute_thread_tuner.cc isa_kernels.cc ${isa_objects}
                   DEPS Eigen3::Eigen OpenMP::OpenMP_CXX)
