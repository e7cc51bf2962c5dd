list(APPEND DC3DCD_CORE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/attribute.cpp
  ${CMAKE_CURRENT_LIST_DIR}/point_cloud.cpp
  ${CMAKE_CURRENT_LIST_DIR}/epoch_pair.cpp)
