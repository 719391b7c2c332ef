# trees/: CART monitor, explanations, tree.json, box partitions, exact boundary distances and the
# kNN perturbation scheme. Knows nothing of robots: depends on common/, nlohmann-json, nanoflann.
dtmr_add_library(NAME trees
  SOURCES samples.cpp decision_tree.cpp box_partition.cpp boundary_distance.cpp knn_perturbation.cpp
  PUBLIC_DEPS dtmr::common nlohmann_json::nlohmann_json
  PRIVATE_DEPS nanoflann::nanoflann)
