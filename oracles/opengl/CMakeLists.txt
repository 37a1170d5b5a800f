# The OpenGL oracle: the adapter (opengl.*) runs the drawing program crosslight-gl (gl_main.cpp,
# OpenGL 4.5 core on Mesa llvmpipe through OSMesa) as a separate process, so a crashing or
# hanging driver cannot take the caller down. Debian package: libosmesa6-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# The oracle's own matrices, culling, light frusta, bias, shadow volumes and planar projection
# (issue 14): written from the definitions, sharing no code with the algorithms it checks.
add_library(cl_gl_geometry gl_geometry.cpp)
target_link_libraries(cl_gl_geometry PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_gl_geometry PUBLIC cl_scene cl_math)

add_executable(crosslight-gl gl_main.cpp)
target_link_libraries(crosslight-gl PRIVATE cl_fp_strict cl_warnings)
# Inputs only: the scene's parameters (cl_oracle_common scene_from_json, cl_scene types), the
# tessellation the parent sends, image I/O. Never cl_raster, cl_shadows or cl_shading (below).
target_link_libraries(crosslight-gl PRIVATE cl_gl_geometry cl_oracle_common cl_scene cl_image PkgConfig::OSMESA
                                            nlohmann_json::nlohmann_json fmt::fmt)
# Beside the crosslight CLI (reports/), where opengl_helper() looks first after $CROSSLIGHT_GL.
set_target_properties(crosslight-gl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/reports)

# An oracle that links the code it checks cannot catch its bugs: fail the configure step if
# crosslight-gl reaches cl_raster, cl_shadows or cl_shading through any library it links.
function(cl_link_closure target out)
    set(seen "")
    set(todo ${target})
    while(todo)
        list(POP_FRONT todo t)
        if(NOT TARGET ${t} OR t IN_LIST seen)
            continue()
        endif()
        list(APPEND seen ${t})
        get_target_property(type ${t} TYPE)
        set(deps "")
        if(NOT type STREQUAL "INTERFACE_LIBRARY")
            get_target_property(direct ${t} LINK_LIBRARIES)
            if(direct)
                list(APPEND deps ${direct})
            endif()
        endif()
        get_target_property(iface ${t} INTERFACE_LINK_LIBRARIES)
        if(iface)
            list(APPEND deps ${iface})
        endif()
        foreach(d IN LISTS deps)
            string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" d "${d}")
            list(APPEND todo ${d})
        endforeach()
    endwhile()
    set(${out} ${seen} PARENT_SCOPE)
endfunction()
cl_link_closure(crosslight-gl gl_links)
foreach(forbidden cl_raster cl_shadows cl_shading)
    if(forbidden IN_LIST gl_links)
        message(FATAL_ERROR "crosslight-gl links ${forbidden}: the opengl oracle must not link "
                            "the algorithms it checks (issue 14)")
    endif()
endforeach()

add_library(cl_oracle_opengl opengl.cpp)
target_link_libraries(cl_oracle_opengl PRIVATE cl_fp_strict cl_warnings)
target_link_libraries(cl_oracle_opengl PUBLIC cl_oracle_common PRIVATE cl_raster cl_shading cl_shadows nlohmann_json::nlohmann_json fmt::fmt)
# The build tree's helper, the last place opengl_helper() looks (tests run from their own folder).
target_compile_definitions(cl_oracle_opengl PRIVATE CL_GL_HELPER_BUILD_PATH="$<TARGET_FILE:crosslight-gl>")
add_dependencies(cl_oracle_opengl crosslight-gl)
