# The stages, in the order data flows through them (docs/ARCHITECTURE.md).
add_library(glint_core_objects STATIC
  core/diagnostics.cpp
  core/code_module.cpp
  core/image_module.cpp
  core/trusted_path.cpp
  core/input_file.cpp
  core/json_nesting.cpp
  core/output_file.cpp
  core/memory.cpp
  core/interrupt.cpp
  core/step_code.cpp
  core/libm_lanes.cpp
  scene/json_source.cpp
  scene/json_reader.cpp
  scene/overrides.cpp
  scene/transform_parser.cpp
  scene/builtin_shapes.cpp
  scene/mesh_repair.cpp
  scene/alpha_mask.cpp
  scene/gltf_files.cpp
  scene/gltf_accessors.cpp
  scene/gltf_cache.cpp
  scene/gltf_import.cpp
  scene/scene_parser.cpp
  scene/scene_from_model.cpp
  texture/texture_image.cpp
  texture/halve_u8_row.cpp
  texture/image_checks.cpp
  texture/exr_decode.cpp
  texture/hdr_decode.cpp
  texture/jpeg_decode.cpp
  texture/png_decode.cpp
  texture/png_rows.cpp
  texture/texture_loader.cpp
  texture/image_cache.cpp
  texture/sampler.cpp
  texture/perlin.cpp
  texture/environment.cpp
  texture/environment_layout.cpp
  plan/render_plan.cpp
  raster/clipper.cpp
  raster/triangle_setup.cpp
  raster/rasterizer.cpp
  raster/depth_span.cpp
  raster/sample_pattern.cpp
  raster/multisample.cpp
  raster/barycentric_planes.cpp
  raster/shadow_map.cpp
  raster/soft_shadow.cpp
  raster/shadow_volume.cpp
  raster/projective_shadow.cpp
  raster/screen_shadows.cpp
  shading/area_light.cpp
  shading/lightmap.cpp
  shading/material_eval.cpp
  shading/mip_pyramids.cpp
  shading/surface_shader.cpp
  shading/interpolation_planes.cpp
  shading/shade_pass.cpp
  shading/surface_aovs.cpp
  shading/shade_batch.cpp
  trace/embree_library.cpp
  trace/ray_tracer.cpp
  technique/registry.cpp
  technique/primary_pass.cpp
  technique/raytraced_primary.cpp
  technique/reflection_maps.cpp
  technique/envmap_reflections.cpp
  technique/shadow_map.cpp
  technique/stencil_shadows.cpp
  technique/projective_shadows.cpp
  technique/lightmap_bake.cpp
  technique/pcss_shadows.cpp
  technique/variance_shadows.cpp
  technique/lightmap_shadows.cpp
  technique/raytraced_shadows.cpp
  technique/raytraced_reflections.cpp
  render/renderer.cpp
  render/tracer_cache.cpp
  film/film.cpp
  film/exr_writer.cpp
  film/exr_chunk_writer.cpp
  film/half_samples.cpp
  film/igzip_level1.cpp
  film/png_writer.cpp
  film/exr_merge.cpp
  film/view_transform.cpp
  compare/image_metrics.cpp
  compare/diff_gate.cpp
  compare/timing.cpp
  compare/image_files.cpp
  compare/worst_region.cpp
  compare/sweep.cpp
  compare/sweep_tasks.cpp
  cluster/slurm_job.cpp
  cluster/slurm_render.cpp
  compare/report_html.cpp
  app/progress.cpp
  app/stats.cpp
)
# The lane loops of the batched shading kernel and of the lane-wise texture lookups vectorize only
# if sqrt need not set errno (its inputs are sums of squares, never negative): results are the same.
set_source_files_properties(shading/shade_batch.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
# The lane-wise texture lookups' floor vectorizes (AVX2 vroundps) only if floating-point
# exceptions need not be preserved: Glint never reads the exception flags, and no value changes.
set_source_files_properties(texture/sampler.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
target_include_directories(glint_core_objects PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Debian's libdeflate (zip chunks of the EXR outputs, film/exr_chunk_writer.h).
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
target_include_directories(glint_core_objects PRIVATE ${LIBDEFLATE_INCLUDE_DIR})
# Debian's Intel ISA-L (igzip: zip level 1, the default, film/exr_chunk_writer.h).
find_library(ISAL_LIBRARY isal REQUIRED)
find_path(ISAL_INCLUDE_DIR isa-l/igzip_lib.h REQUIRED)
target_include_directories(glint_core_objects PRIVATE ${ISAL_INCLUDE_DIR})
# report.html's template, embedded as a C++ raw string literal (compare/report_html.cpp); editing
# it re-runs the configure step.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/compare/report_page.html GLINT_REPORT_PAGE)
configure_file(compare/report_page.inc.in ${CMAKE_CURRENT_BINARY_DIR}/generated/report_page.inc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS compare/report_page.html)
# The previews' OpenColorIO config (film/view_transform.cpp), embedded the same way.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/film/glint.ocio GLINT_OCIO_CONFIG)
configure_file(film/glint_ocio.inc.in ${CMAKE_CURRENT_BINARY_DIR}/generated/glint_ocio.inc @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS film/glint.ocio)
target_include_directories(glint_core_objects PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_definitions(glint_core_objects PUBLIC GLINT_VERSION="${PROJECT_VERSION}"
  GLINT_BUILD_TYPE="${CMAKE_BUILD_TYPE}" GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_compile_definitions(glint_core_objects PRIVATE GLINT_IMAGEIO_BUILD_PATH="$<TARGET_FILE:glint_imageio>"
  GLINT_COLORIO_BUILD_PATH="$<TARGET_FILE:glint_colorio>")
# No OpenImageIO here: it is the image module's (core/image_module.h says why). No Embree either:
# its headers only, the library is loaded when a render first traces rays (trace/embree_library.h).
target_include_directories(glint_core_objects PUBLIC $<TARGET_PROPERTY:embree,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(glint_core_objects PUBLIC
  OpenEXR::OpenEXR OpenEXR::OpenEXRCore nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF
  TBB::tbb glm::glm fmt::fmt ZLIB::ZLIB PNG::PNG JPEG::JPEG ${LIBDEFLATE_LIBRARY} ${ISAL_LIBRARY} ${CMAKE_DL_LIBS})

# The image module, libglint_imageio.so, next to the executable: everything that needs
# OpenImageIO, loaded on first use (core/image_module.h). It is built from these headers and calls
# back into the program that loads it, which exports Glint's symbols for it (glint_exports.list)
# and holds all of glint_core (whole archive), whatever it calls itself.
add_library(glint_imageio MODULE
  imageio/texture_decoder.cpp
  imageio/image_writer.cpp
  imageio/image_files.cpp
  imageio/exr_merge.cpp
)
target_include_directories(glint_imageio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(glint_imageio PRIVATE $<TARGET_PROPERTY:glint_core_objects,INTERFACE_COMPILE_DEFINITIONS>)
target_link_libraries(glint_imageio PRIVATE OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF
  TBB::tbb glm::glm fmt::fmt)

# The colour module, libglint_colorio.so, next to the executable: OpenColorIO's view transforms,
# loaded when a preview first needs OpenColorIO's values (colorio/view_processor.h). It calls
# nothing of Glint's; the config it applies is embedded in it.
add_library(glint_colorio MODULE colorio/view_processor.cpp)
target_include_directories(glint_colorio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(glint_colorio PRIVATE PkgConfig::OpenColorIO)

# What every program built on Glint links: the whole core, its symbols exported for the module.
add_library(glint_core INTERFACE)
target_link_libraries(glint_core INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,glint_core_objects>")
target_link_options(glint_core INTERFACE "-Wl,--dynamic-list=${CMAKE_CURRENT_SOURCE_DIR}/glint_exports.list")
add_dependencies(glint_core glint_imageio glint_colorio)

# The program: every command (app/main.cpp).
add_executable(glint-bin app/main.cpp app/commands.cpp app/cluster_commands.cpp app/huge_pages.cpp)
target_link_libraries(glint-bin PRIVATE glint_core CLI11::CLI11)
# scene-from writes "$schema" as a path to this schema, relative to the scene it writes.
target_compile_definitions(glint-bin PRIVATE GLINT_SCHEMA_FILE="${PROJECT_SOURCE_DIR}/schema/scene.schema.json")

# What a user runs: a launcher that starts glint-bin, beside it, with huge pages (app/launcher.cpp).
# It links none of the program's libraries; libstdc++ statically too (one library fewer to load)
# except under the sanitizers, whose runtime replaces the C++ allocation functions.
add_executable(glint app/launcher.cpp app/huge_pages.cpp core/trusted_path.cpp core/diagnostics.cpp)
target_include_directories(glint PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(NOT GLINT_SANITIZE AND NOT GLINT_FUZZ)
  target_link_options(glint PRIVATE -static-libstdc++ -static-libgcc)
endif()
add_dependencies(glint glint-bin)
