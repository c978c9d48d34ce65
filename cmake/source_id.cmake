# Writes OUT: the sha256 of the plugin's sources as they are when the plugin is linked (every file
# under src-plugin/ and CMakeLists.txt, by relative path and content, in sorted order). Run after
# each link of pericrackplugin (POST_BUILD); pericrack/run/worker.py records it with a result, so that a
# rebuild of the same sources on another machine (other bytes: paths, time stamps) still reuses the
# results of a study, and any change of the sources does not.
#   cmake -DROOT=<source dir> -DOUT=<file> -P cmake/source_id.cmake
file(GLOB_RECURSE _files RELATIVE "${ROOT}" "${ROOT}/src-plugin/*")
list(APPEND _files CMakeLists.txt)
list(SORT _files)
set(_all "")
foreach(_f IN LISTS _files)
  file(SHA256 "${ROOT}/${_f}" _h)
  string(APPEND _all "${_f} ${_h}\n")
endforeach()
string(SHA256 _id "${_all}")
file(WRITE "${OUT}" "${_id}\n")
