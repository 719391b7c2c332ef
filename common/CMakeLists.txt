dtmr_add_library(NAME common
  SOURCES input_error.cpp csv.cpp atomic_file.cpp svg.cpp exact_double.cpp parallel.cpp statistics.cpp
  PUBLIC_DEPS Threads::Threads)
