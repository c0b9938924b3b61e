# One folder of tests per stage; each registers its GoogleTest executables with ctest.
foreach(dir common imageio dataset msgs interop sim vision filter calib depth eval record bridge monitor sync core integration robustness fuzz deploy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
