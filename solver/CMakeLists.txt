# Each folder is a library that links only the folders below it:
#   problem  -> mesh, quadrature        the scene, materials, boundaries, the problem's layout
#   rays     -> problem                 curved rays through the index, cameras
#   linear   -> (MPI, PETSc)            Krylov, graph and diffusion solves; ranks; field memory
#   sweep    -> problem                 the kernels and the batches they sweep
#   terms    -> problem, sweep, linear  one operator term per file, the registry
#   core     -> terms, sweep, linear, rays, problem  the solver, its iterations, DSA, time steps
#   io       -> core                    decks in, files out
#   app      -> io                      the commands
#   python   -> app                     the Python module over the commands
# A call into a folder above fails to link (static libraries resolve in this order), and
# the folder_layers test refuses an include against it (scripts/check-layers).
set(ordinate_libraries_private muparser::muparser ordinate_warnings)

add_library(ordinate_problem problem/scene.cpp problem/materials.cpp problem/planck.cpp
            problem/boundary_conditions.cpp)
target_include_directories(ordinate_problem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ordinate_problem PUBLIC ordinate_mesh ordinate_quadrature OpenMP::OpenMP_CXX
                      PRIVATE ${ordinate_libraries_private})

# Curved rays through the index at any point (the ray equation, cells crossed, cameras).
add_library(ordinate_rays rays/ray_path.cpp rays/ray_radiance.cpp rays/camera.cpp
            rays/beam_deposition.cpp rays/final_gather.cpp)
target_link_libraries(ordinate_rays PUBLIC ordinate_problem PRIVATE ordinate_warnings)

add_library(ordinate_linear linear/memory.cpp linear/petsc_runtime.cpp linear/krylov.cpp
            linear/graph_poisson.cpp linear/decomposition.cpp linear/ranks.cpp linear/shell_cg.cpp)
target_include_directories(ordinate_linear PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ordinate_linear PUBLIC OpenMP::OpenMP_CXX MPI::MPI_CXX
                      PRIVATE PkgConfig::PETSC ordinate_warnings)

add_library(ordinate_sweep sweep/sweep_layout.cpp sweep/sweep_kernel.cpp
            sweep/sweep_kernel_refraction.cpp)
target_link_libraries(ordinate_sweep PUBLIC ordinate_problem PRIVATE ordinate_warnings)

add_library(ordinate_terms terms/refraction.cpp terms/angular_reconstruction.cpp
            terms/absorption.cpp terms/scattering.cpp terms/emission.cpp
            terms/first_collision_source.cpp terms/time_derivative.cpp terms/frequency_shift.cpp
            terms/term_set.cpp terms/registry.cpp)
target_link_libraries(ordinate_terms PUBLIC ordinate_problem ordinate_sweep ordinate_linear
                      PRIVATE ${ordinate_libraries_private})

# Physics and numerics: no I/O here.
add_library(ordinate_core
  core/sweep_plan.cpp
  core/block_exchange.cpp
  core/transport_solver.cpp
  core/transport_sweep.cpp
  core/iterations.cpp
  core/anderson.cpp
  core/diffusion.cpp
  core/diffusion_ranks.cpp
  core/diffusion_upwind.cpp
  core/diffusion_vertex.cpp
  core/moments.cpp
  core/balance.cpp
  core/effects.cpp
  core/probes.cpp
  core/probe_gather.cpp
  core/uncollided.cpp
  core/first_collision.cpp
  core/reference_check.cpp
  core/error_estimate.cpp
  core/problem_size.cpp
  core/simulation.cpp
  core/time_stepper.cpp
  core/wall_fluxes.cpp)
target_link_libraries(ordinate_core PUBLIC ordinate_terms ordinate_sweep ordinate_linear
                      ordinate_rays ordinate_problem PRIVATE muparser::muparser PkgConfig::PETSC ordinate_warnings)

# The git commit of the sources, regenerated on every build (cmake/build_id.cmake).
set(ORDINATE_BUILD_ID_CPP ${CMAKE_BINARY_DIR}/generated/build_id.cpp)
add_custom_target(ordinate_build_id_source
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/generated
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${ORDINATE_BUILD_ID_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/build_id.cmake
  BYPRODUCTS ${ORDINATE_BUILD_ID_CPP}
  COMMENT "Recording the git commit")
add_library(ordinate_build_id STATIC ${ORDINATE_BUILD_ID_CPP})
add_dependencies(ordinate_build_id ordinate_build_id_source)
target_include_directories(ordinate_build_id PUBLIC ${PROJECT_SOURCE_DIR})

# Decks in, files out.
add_library(ordinate_io io/deck_reader.cpp io/deck_sections.cpp io/deck_fields.cpp io/image_arrays.cpp io/atomic_file.cpp io/csv_writer.cpp io/checkpoint.cpp io/json_writer.cpp io/vtk_writer.cpp io/camera_writer.cpp io/summary_writer.cpp)
target_link_libraries(ordinate_io PUBLIC ordinate_core ordinate_build_id nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus muparser::muparser
                      ${VTK_LIBRARIES} ordinate_warnings)
target_compile_definitions(ordinate_io PRIVATE ORDINATE_VERSION="${PROJECT_VERSION}")
vtk_module_autoinit(TARGETS ordinate_io MODULES ${VTK_LIBRARIES})

# The programs' allocation policy (huge-page fields, freed memory kept): an object the
# executables link, never the libraries.
add_library(ordinate_process_allocator OBJECT app/process_allocator.cpp)
target_include_directories(ordinate_process_allocator PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ordinate_process_allocator PRIVATE ordinate_warnings)

# The commands (run, check, study, --target-error), independent of the command line: a
# library, so that a test can run them on a deck with terms of its own (registry.hpp).
add_library(ordinate_app app/commands.cpp app/check_command.cpp app/run_output.cpp
            app/cost_estimate.cpp app/progress.cpp app/study.cpp app/observed_order.cpp app/refinement.cpp
            app/companions.cpp app/target_error.cpp app/distributed.cpp)
target_compile_definitions(ordinate_app PRIVATE ORDINATE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
target_link_libraries(ordinate_app PUBLIC ordinate_io PRIVATE ordinate_warnings)

add_executable(ordinate app/main.cpp)
target_link_libraries(ordinate PRIVATE ordinate_app ordinate_process_allocator CLI11::CLI11
                      ordinate_warnings)
target_compile_definitions(ordinate PRIVATE ORDINATE_VERSION="${PROJECT_VERSION}")
set_target_properties(ordinate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

install(TARGETS ordinate RUNTIME DESTINATION bin)

# The Python module over the commands (solver/python).
if(ORDINATE_BUILD_PYTHON)
  add_subdirectory(python)
endif()
