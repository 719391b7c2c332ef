dtmr_add_test(NAME common_test
  SOURCES csv_test.cpp atomic_file_test.cpp exact_double_test.cpp parallel_test.cpp
          statistics_test.cpp json_test.cpp angle_test.cpp job_runner_test.cpp utf8_test.cpp
  DEPS dtmr::common rapidcheck rapidcheck_gtest)
