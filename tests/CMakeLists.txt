find_package(GTest REQUIRED)
include(GoogleTest)

add_library(ordinate_test_support STATIC support/deck_runner.cpp)
target_link_libraries(ordinate_test_support PUBLIC ordinate_io GTest::gtest)
target_compile_definitions(ordinate_test_support PUBLIC ORDINATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# ordinate_test(NAME LABEL SOURCES...): one gtest executable, each case a labelled ctest.
function(ordinate_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE ordinate_test_support GTest::gtest_main ordinate_warnings)
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

ordinate_test(quadrature_test unit unit/quadrature_test.cpp)
ordinate_test(grid_test unit unit/grid_test.cpp)
ordinate_test(ray_path_test unit unit/ray_path_test.cpp)
ordinate_test(sweep_kernel_test unit unit/sweep_kernel_test.cpp)
ordinate_test(angular_reconstruction_test unit unit/angular_reconstruction_test.cpp)
ordinate_test(checkpoint_test unit unit/checkpoint_test.cpp)
ordinate_test(observed_order_test unit unit/observed_order_test.cpp)
target_link_libraries(observed_order_test PRIVATE ordinate_app)
ordinate_test(deck_reader_test unit unit/deck_reader_test.cpp)
ordinate_test(vtk_output_test unit unit/vtk_output_test.cpp)
target_link_libraries(vtk_output_test PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS vtk_output_test MODULES ${VTK_LIBRARIES})
ordinate_test(analytic_test regression regression/analytic_test.cpp)
ordinate_test(transient_test regression regression/transient_test.cpp)
ordinate_test(thermal_test regression regression/thermal_test.cpp)
ordinate_test(wall_test regression regression/wall_test.cpp)
ordinate_test(refraction_test regression regression/refraction_test.cpp)
ordinate_test(camera_test regression regression/camera_test.cpp)
ordinate_test(beam_test regression regression/beam_test.cpp)
ordinate_test(gather_test regression regression/gather_test.cpp)
# A term of the test's own, registered and run through check, run and the error estimate.
ordinate_test(registered_term_test regression regression/registered_term_test.cpp)
target_link_libraries(registered_term_test PRIVATE ordinate_app)
ordinate_test(planck_test unit unit/planck_test.cpp)
ordinate_test(uncollided_test unit unit/uncollided_test.cpp)
ordinate_test(diffusion_test unit unit/diffusion_test.cpp)
ordinate_test(error_estimate_test unit unit/error_estimate_test.cpp)
ordinate_test(linear_test unit unit/linear_test.cpp)
# The programs' allocator too: the memory test checks what `ordinate` allocates.
target_link_libraries(linear_test PRIVATE PkgConfig::PETSC ordinate_process_allocator)
ordinate_test(mms_test mms mms/mms_test.cpp)
ordinate_test(stability_test stability stability/stability_test.cpp)
ordinate_test(dsa_test stability stability/dsa_test.cpp)
ordinate_test(reliability_test reliability reliability/reliability_test.cpp)

# The command line, as a user runs it: errors name file and line and write nothing.
add_test(NAME cli_errors COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/cli_errors.sh $<TARGET_FILE:ordinate>
         ${CMAKE_CURRENT_SOURCE_DIR}/regression/decks)
set_tests_properties(cli_errors PROPERTIES LABELS cli)
add_test(NAME mpi_ranks COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression/mpi_ranks.sh $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(mpi_ranks PROPERTIES LABELS mpi)

# Every example deck runs and matches the reference values stored beside it.
add_test(NAME example_reed COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_reed.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR}/examples/benchmarks)
set_tests_properties(example_reed PROPERTIES LABELS example)

# Error bars against true errors on every deck with an exact or independent reference.
add_test(NAME error_effectivity COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/error/check_effectivity.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(error_effectivity PROPERTIES LABELS error)
add_test(NAME error_target COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/error/check_target_error.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(error_target PROPERTIES LABELS error)

# The price of accuracy: a study runs, writes its table and plots, measures orders.
add_test(NAME study_reed COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_study.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR}/examples/benchmarks)
set_tests_properties(study_reed PROPERTIES LABELS study)

# Example decks that carry their own reference values (bending_beam and luneburg_lens
# run inside refraction_test, reed in example_reed).
foreach(deck graded_index_box hot_wall_slab kobayashi1_ii)
  add_test(NAME example_${deck} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_example.py
           $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR}/examples/benchmarks/${deck}.toml)
  set_tests_properties(example_${deck} PROPERTIES LABELS example)
endforeach()

# The benchmark suite, quick form: one test per benchmark, failing outside tolerance.
foreach(bench reed kobayashi1_i kobayashi1_ii line_source line_source_first_collision slab_iso slab_hg slab_thick_iso time_refraction dispersive_pulse luneburg_lens hot_wall_slab graded_index_box)
  add_test(NAME benchmark_${bench}
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/benchmarks --quick --only ${bench}
                   --exe $<TARGET_FILE:ordinate> --out ${CMAKE_CURRENT_BINARY_DIR}/benchmark_${bench})
  set_tests_properties(benchmark_${bench} PROPERTIES LABELS benchmark)
endforeach()

# The output as a real ParaView sees it (pvbatch under xvfb-run).
add_test(NAME paraview_headless COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/paraview/check_paraview.sh
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(paraview_headless PROPERTIES LABELS paraview)

# Seeded mutation fuzzing of the deck reader (tests/fuzz/deck_fuzz.cpp): a fixed number
# of inputs here; scripts/sanitize runs more under ASan + UBSan, and longer runs are a
# matter of --inputs (docs/testing.md, "Fuzzing the deck reader").
add_executable(deck_fuzz fuzz/deck_fuzz.cpp)
target_link_libraries(deck_fuzz PRIVATE ordinate_io ordinate_warnings)
add_test(NAME deck_fuzz COMMAND deck_fuzz --inputs 20000 --seed 1 ${PROJECT_SOURCE_DIR}/examples
         ${PROJECT_SOURCE_DIR}/tests/regression/decks ${PROJECT_SOURCE_DIR}/tests/bench)
set_tests_properties(deck_fuzz PROPERTIES LABELS reliability TIMEOUT 600)
# The same for checkpoints and field images (tests/fuzz/file_fuzz.cpp), each in its own
# scratch directory under the build.
add_executable(file_fuzz fuzz/file_fuzz.cpp)
target_link_libraries(file_fuzz PRIVATE ordinate_io ${VTK_LIBRARIES} ordinate_warnings)
vtk_module_autoinit(TARGETS file_fuzz MODULES ${VTK_LIBRARIES})
foreach(kind checkpoint image)
  add_test(NAME file_fuzz_${kind} COMMAND file_fuzz ${kind} --inputs 20000 --seed 1
           ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(file_fuzz_${kind} PROPERTIES LABELS reliability TIMEOUT 600)
endforeach()

# Refraction's G against exact curved rays (scripts/reference/curved_rays.py).
add_test(NAME curved_rays COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_curved_rays.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(curved_rays PROPERTIES LABELS regression)

# The Luneburg lens's focal column (G profile, the focal length) against the rays of the
# deck's discrete beam (scripts/reference/luneburg_profile.py).
add_test(NAME luneburg_profile COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_luneburg_profile.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(luneburg_profile PROPERTIES LABELS regression)

# Line-outs, probe spectra and time series against answers known independently of them.
add_test(NAME time_boundaries COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_time_boundaries.py
         $<TARGET_FILE:ordinate>)
set_tests_properties(time_boundaries PROPERTIES LABELS regression)
add_test(NAME volume_fractions COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_volume_fractions.py
         $<TARGET_FILE:ordinate>)
set_tests_properties(volume_fractions PROPERTIES LABELS regression)
add_test(NAME output_files COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_output_files.py
         $<TARGET_FILE:ordinate>)
set_tests_properties(output_files PROPERTIES LABELS regression)

# Every key the deck reader accepts is documented in docs/decks.md.
add_test(NAME deck_keys_documented COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/unit/check_deck_keys_documented.py
         ${PROJECT_SOURCE_DIR})
set_tests_properties(deck_keys_documented PROPERTIES LABELS unit)

# A transient run stopped by SIGINT and restarted from its checkpoint reproduces the
# uninterrupted run bitwise.
add_test(NAME restart_bitwise COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_restart.py
         $<TARGET_FILE:ordinate>)
set_tests_properties(restart_bitwise PROPERTIES LABELS regression)

# The gallery: each scene runs, converges, closes its balance and writes what it lists.
foreach(deck furnace grin_rod lens_camera stellar_slab transient_glow)
  add_test(NAME gallery_${deck} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_gallery.py
           $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR}/examples/gallery/${deck}.toml)
  set_tests_properties(gallery_${deck} PROPERTIES LABELS example)
endforeach()

# A Henyey-Greenstein deck without solver.scattering_order gets the order its accuracy asks for.
add_test(NAME scattering_order_by_accuracy COMMAND /usr/bin/python3
         ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_scattering_order.py $<TARGET_FILE:ordinate>
         ${CMAKE_CURRENT_SOURCE_DIR}/regression/decks/hg_default_order.toml)
set_tests_properties(scattering_order_by_accuracy PROPERTIES LABELS regression)

# The benchmark runner fails a benchmark that asserts nothing.
add_test(NAME benchmark_runner COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/examples/check_benchmark_runner.py
         ${PROJECT_SOURCE_DIR})
set_tests_properties(benchmark_runner PROPERTIES LABELS benchmark)

# SIGINT during first-collision ray tracing stops the run at once (issue 32, item 12).
add_test(NAME interrupt_tracing COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_interrupt_tracing.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(interrupt_tracing PROPERTIES LABELS regression)

# One run per output directory, file-size limits and stale temporaries (issue 32, items 2, 6, 7).
add_test(NAME output_directory_rules COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_output_dir.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(output_directory_rules PROPERTIES LABELS regression)

# scripts/plot_line.py plots the flux along the line, F · t, not F_x (issue 31, item 7).
add_test(NAME plot_scripts COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_plot_scripts.py
         ${PROJECT_SOURCE_DIR})
set_tests_properties(plot_scripts PROPERTIES LABELS regression)

# summary.json's timing adds up over the whole run, transients included (issue 30, item 4).
add_test(NAME timing_accounts COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_timing.py
         $<TARGET_FILE:ordinate> ${PROJECT_SOURCE_DIR})
set_tests_properties(timing_accounts PROPERTIES LABELS regression)

# A field image decodes only its named array, and counts in the memory estimate (issue 32, item 10).
add_test(NAME image_arrays COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_image_arrays.py
         $<TARGET_FILE:ordinate>)
set_tests_properties(image_arrays PROPERTIES LABELS regression)

# The Python module (solver/python) against the command line, and the scan example.
if(ORDINATE_BUILD_PYTHON)
  set(ordinate_python_env PYTHONPATH=${PROJECT_BINARY_DIR}/python ORDINATE_EXE=$<TARGET_FILE:ordinate>
      ORDINATE_SOURCE=${PROJECT_SOURCE_DIR})
  add_test(NAME python_module COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
           ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS python ENVIRONMENT "${ordinate_python_env}")
  add_test(NAME python_scan_example COMMAND /usr/bin/python3
           ${PROJECT_SOURCE_DIR}/examples/python/scan_slab.py --out ${CMAKE_CURRENT_BINARY_DIR}/python_scan)
  set_tests_properties(python_scan_example PROPERTIES LABELS python ENVIRONMENT "${ordinate_python_env}")
endif()
