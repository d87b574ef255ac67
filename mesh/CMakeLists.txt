add_library(ordinate_mesh grid.cpp)
target_include_directories(ordinate_mesh PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ordinate_mesh PUBLIC glm::glm PRIVATE ordinate_warnings)
