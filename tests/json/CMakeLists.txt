craned_unit_test(test_json SOURCES json_test.cpp LIBS craned_json)
