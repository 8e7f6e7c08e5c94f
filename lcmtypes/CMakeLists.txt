# Message schema: lcm-gen C++ headers, the checked-decode support code and the
# DDS envelope are generated at build time (nothing generated is committed); a
# Java jar of the same types lets lcm-spy decode the project's channels.
file(GLOB LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
set(GEN_ROOT ${PROJECT_BINARY_DIR}/gen)
set(GEN_DIR ${GEN_ROOT}/lcmtypes)

set(LCM_HEADERS "")
foreach(lcm_file ${LCM_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  list(APPEND LCM_HEADERS ${GEN_DIR}/ddpgfd_msgs/${type_name}.hpp)
endforeach()

add_custom_command(
  OUTPUT ${LCM_HEADERS}
  COMMAND ${LCM_GEN} -x --cpp-hpath ${GEN_DIR} ${LCM_FILES}
  DEPENDS ${LCM_FILES}
  COMMENT "lcm-gen: C++ message headers")

set(SUPPORT_HEADERS ${GEN_DIR}/message_checks.h ${GEN_DIR}/message_fill.h ${GEN_DIR}/message_list.h)
add_custom_command(
  OUTPUT ${SUPPORT_HEADERS}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_support.py
          --out-dir ${GEN_DIR} ${LCM_FILES}
  DEPENDS ${LCM_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/gen_message_support.py
  COMMENT "checked-decode support for the message types")

add_custom_target(ddpgfd_lcmtypes_gen DEPENDS ${LCM_HEADERS} ${SUPPORT_HEADERS})

# Message types: header-only (lcm-gen output), plus liblcm for the bus.
add_library(ddpgfd_lcmtypes INTERFACE)
add_library(ddpgfd::lcmtypes ALIAS ddpgfd_lcmtypes)
add_dependencies(ddpgfd_lcmtypes ddpgfd_lcmtypes_gen)
# Generated headers include each other as "ddpgfd_msgs/x.hpp"; project code
# includes them as "lcmtypes/ddpgfd_msgs/x.hpp" (repo-root style).
target_include_directories(ddpgfd_lcmtypes SYSTEM INTERFACE ${GEN_ROOT} ${GEN_DIR})
target_link_libraries(ddpgfd_lcmtypes INTERFACE ${LCM_LIBRARY})

# DDS envelope (idlc -> C).
idlc_generate(TARGET ddpgfd_dds_envelope FILES ${CMAKE_CURRENT_SOURCE_DIR}/envelope.idl
              DEFAULT_EXTENSIBILITY final)

# Java jar for lcm-spy.
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND LCM_JAR)
  set(JAVA_SRC ${PROJECT_BINARY_DIR}/gen/java)
  set(JAVA_CLASSES ${PROJECT_BINARY_DIR}/gen/java_classes)
  set(TYPES_JAR ${PROJECT_BINARY_DIR}/ddpgfd_lcmtypes.jar)
  add_custom_command(
    OUTPUT ${TYPES_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${JAVA_SRC} ${JAVA_CLASSES}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${JAVA_SRC} ${JAVA_CLASSES}
    COMMAND ${LCM_GEN} --java --jpath ${JAVA_SRC} ${LCM_FILES}
    COMMAND ${CMAKE_COMMAND} -DJAVAC=${Java_JAVAC_EXECUTABLE} -DJAR=${Java_JAR_EXECUTABLE}
            -DLCM_JAR=${LCM_JAR} -DSRC=${JAVA_SRC} -DCLASSES=${JAVA_CLASSES} -DOUT=${TYPES_JAR}
            -P ${PROJECT_SOURCE_DIR}/cmake/BuildTypesJar.cmake
    DEPENDS ${LCM_FILES} ${PROJECT_SOURCE_DIR}/cmake/BuildTypesJar.cmake
    COMMENT "lcm-gen --java: ddpgfd_lcmtypes.jar for lcm-spy")
  add_custom_target(ddpgfd_lcmtypes_jar ALL DEPENDS ${TYPES_JAR})
  install(FILES ${TYPES_JAR} DESTINATION share/java)
else()
  message(WARNING "javac, jar or lcm.jar not found: no types jar for lcm-spy (run scripts/setup)")
endif()
