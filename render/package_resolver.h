// Where a URDF mesh reference points on disk: `package://pkg/rest` through a package search path,
// `file://` URIs, absolute paths, and paths relative to the URDF file's directory.
#pragma once

#include <string>
#include <vector>

namespace transteleop {

// The directories searched for `package://` URIs, in order: the explicit ones first (e.g. from
// --package-path), then the entries of a ROS_PACKAGE_PATH-style list (colon-separated).
std::vector<std::string> package_search_path(const std::vector<std::string>& explicit_dirs,
                                             const std::string& ros_package_path);

// The result of resolving one reference: `path` is the first candidate that exists ("" if none),
// `tried` every candidate looked at, in order, for the error message when none exists.
struct ResolvedPath {
  std::string path;
  std::vector<std::string> tried;
};

// Candidates for `package://pkg/rest`, for each search directory `dir`:
//   <dir>/pkg/rest                      (dir holds packages), then
//   <dir>/rest if dir is the package pkg (its package.xml says <name>pkg</name>, or it has no
//                                         package.xml and its directory name is pkg).
// `file:///abs` is /abs; other absolute paths are taken as they are; relative ones are relative to
// `urdf_dir` (the directory of the URDF file; "" means the current directory).
ResolvedPath resolve_resource_path(const std::string& uri, const std::string& urdf_dir,
                                   const std::vector<std::string>& search_path);

// The <name> of a ROS package.xml in `dir`, or "" if there is none or it has no name element.
std::string package_xml_name(const std::string& dir);

}  // namespace transteleop
