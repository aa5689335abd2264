# SPDX-License-Identifier: MIT
add_executable(twincal src/main.cc src/fk_command.cc src/q_parse.cc)
target_include_directories(twincal PRIVATE src)
target_link_libraries(twincal PRIVATE twincal::kinematics CLI11::CLI11 nlohmann_json::nlohmann_json)
