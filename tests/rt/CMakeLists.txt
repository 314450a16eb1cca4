craned_unit_test(test_rt SOURCES rt_test.cpp LIBS craned_rt Threads::Threads)
