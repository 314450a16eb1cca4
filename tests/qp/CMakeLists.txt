# The QP solver: KKT conditions on random problems, hand-made degenerate and
# infeasible cases, the LDL' updates; and, outside sanitizer builds, that
# solve() allocates nothing.
add_library(craned_qp_test_problems STATIC qp_test_problems.cpp)
target_link_libraries(craned_qp_test_problems PUBLIC craned_qp)

craned_unit_test(test_qp
  SOURCES test_qp_random.cpp test_qp_cases.cpp test_gram_ldl.cpp
  LIBS craned_qp craned_qp_test_problems)

if(TARGET craned_alloc_counter)
  craned_unit_test(test_qp_alloc
    SOURCES test_qp_alloc.cpp
    LIBS craned_qp craned_qp_test_problems craned_alloc_counter)
endif()
