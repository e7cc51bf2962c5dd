dc3dcd_add_test(NAME test_cloud SOURCES test_cloud.cpp LABELS unit)
