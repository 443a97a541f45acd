# Stage 2 of the joint-path solver (urcam::solvers PathProblem / solve_path): derivatives against
# central differences, line / circle solved to tolerance with an independent DH FK check,
# tolerance and free-Z exploited, clearance hook, both back-ends, bad input.
urcam_add_gtest(path_nlp_test SOURCES path_nlp_test.cpp LIBS urcam::solvers urcam::robots)
