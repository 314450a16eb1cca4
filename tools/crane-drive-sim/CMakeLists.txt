# crane-drive-sim: a CiA 402 drive and a CiA 406 encoder on a SocketCAN
# interface, coupled to the simulated plant (see main.cpp).
add_executable(crane-drive-sim main.cpp)
target_link_libraries(crane-drive-sim PRIVATE craned_tool_cli craned_canopen_sim craned_model craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-drive-sim PRIVATE -Wno-null-dereference)
