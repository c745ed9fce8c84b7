#include "render/package_resolver.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace transteleop {
namespace fs = std::filesystem;
namespace {

bool is_file(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

// Tries `candidate`: records it and, if it is the first that exists, keeps it.
void consider(const fs::path& candidate, ResolvedPath* out) {
  const std::string p = candidate.lexically_normal().string();
  out->tried.push_back(p);
  if (out->path.empty() && is_file(p)) out->path = p;
}

// "a/b/" and "a/b" both name the directory "b".
std::string directory_name(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

std::vector<std::string> package_search_path(const std::vector<std::string>& explicit_dirs,
                                             const std::string& ros_package_path) {
  std::vector<std::string> dirs;
  for (const std::string& d : explicit_dirs) {
    if (!d.empty()) dirs.push_back(d);
  }
  std::stringstream entries(ros_package_path);
  std::string entry;
  while (std::getline(entries, entry, ':')) {
    if (!entry.empty()) dirs.push_back(entry);
  }
  return dirs;
}

std::string package_xml_name(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "package.xml");
  if (!in) return "";
  std::stringstream text;
  text << in.rdbuf();
  // package.xml is small and its <name> element plain text; a full XML parse is not needed.
  const std::string xml = text.str();
  const size_t open = xml.find("<name>");
  if (open == std::string::npos) return "";
  const size_t begin = open + 6;
  const size_t close = xml.find("</name>", begin);
  if (close == std::string::npos) return "";
  std::string name = xml.substr(begin, close - begin);
  const size_t first = name.find_first_not_of(" \t\r\n");
  const size_t last = name.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : name.substr(first, last - first + 1);
}

ResolvedPath resolve_resource_path(const std::string& uri, const std::string& urdf_dir,
                                   const std::vector<std::string>& search_path) {
  ResolvedPath out;
  const std::string kPackage = "package://";
  const std::string kFile = "file://";
  if (uri.rfind(kPackage, 0) == 0) {
    const std::string rest_of_uri = uri.substr(kPackage.size());
    const size_t slash = rest_of_uri.find('/');
    const std::string package = rest_of_uri.substr(0, slash);
    const std::string rest = slash == std::string::npos ? "" : rest_of_uri.substr(slash + 1);
    for (const std::string& dir : search_path) {
      consider(fs::path(dir) / package / rest, &out);
      const std::string declared = package_xml_name(dir);
      const bool dir_is_package =
          declared.empty() ? directory_name(dir) == package : declared == package;
      if (dir_is_package) consider(fs::path(dir) / rest, &out);
    }
    return out;
  }
  if (uri.rfind(kFile, 0) == 0) {
    consider(fs::path(uri.substr(kFile.size())), &out);
    return out;
  }
  const fs::path p(uri);
  if (p.is_absolute()) {
    consider(p, &out);
  } else {
    consider((urdf_dir.empty() ? fs::path(".") : fs::path(urdf_dir)) / p, &out);
  }
  return out;
}

}  // namespace transteleop
