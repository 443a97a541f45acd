urcam_add_gtest(core_test
  SOURCES pose_test.cpp kinematic_chain_test.cpp ur_ik_test.cpp trajectory_csv_test.cpp
  LIBS urcam::core)
urcam_add_gtest(units_test SOURCES units_test.cpp LIBS urcam::core)
urcam_add_gtest(job_file_test SOURCES job_file_test.cpp LIBS urcam::core)
urcam_add_gtest(numeric_ik_test SOURCES numeric_ik_test.cpp LIBS urcam::robots)
