# Time inside the path NLP (urcam::solvers solve_path_coupled): derivatives against central
# differences, the one-joint trapezoid, limits at the solution and at 1 kHz, 1 606 waypoints.
urcam_add_gtest(coupled_timing_test SOURCES coupled_timing_test.cpp LIBS urcam::solvers urcam::robots)
