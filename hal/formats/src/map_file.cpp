// Map folder loading: a line-numbered check of the OBJ and MTL text, tinyobjloader for the
// geometry, and the landmarks CSV.
#include "syclop/formats/map_file.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <span>
#include <sstream>

#include "syclop/formats/floorplan_file.hpp"
#include "syclop/formats/text_file.hpp"
#include "syclop/formats/text_parse.hpp"

namespace syclop {

namespace {

constexpr const char* kLandmarksHeader = "id,x,y,z";
constexpr const char* kLandmarksSizedHeader = "id,x,y,z,square_w,square_h";

std::string dirOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

struct MtlInfo {
  std::map<std::string, float> albedo;
};

Result<MtlInfo> scanMtl(const std::string& text, const std::string& path) {
  MtlInfo info;
  std::map<std::string, int> defined;  // name -> line
  std::string current;
  int currentLine = 0;
  bool currentHasKd = true;
  const auto where = [&](int line) { return path + ":" + std::to_string(line) + ": "; };
  std::optional<Error> e =
      forEachWordLine(text, [&](int line, const auto& t) -> std::optional<Error> {
        if (t[0] == "newmtl") {
          if (!currentHasKd)
            return Error{where(currentLine) + "material '" + current + "' has no Kd"};
          if (t.size() != 2) return Error{where(line) + "expected 'newmtl NAME'"};
          current = std::string(t[1]);
          if (defined.count(current))
            return Error{where(line) + "material '" + current + "' defined twice (first on line " +
                         std::to_string(defined[current]) + ")"};
          defined[current] = line;
          currentLine = line;
          currentHasKd = false;
        } else if (t[0] == "Kd") {
          if (current.empty()) return Error{where(line) + "Kd before any newmtl"};
          double kd[3];
          bool good = t.size() == 4;
          for (size_t k = 0; good && k < 3; ++k) {
            const std::optional<double> v = parseFinite(t[k + 1]);
            good = v && *v >= 0 && *v <= 1;
            if (good) kd[k] = *v;
          }
          if (!good)
            return Error{where(line) + "Kd of material '" + current +
                         "' must be three numbers in 0..1, got '" + joinWords(t) + "'"};
          info.albedo[current] = float((kd[0] + kd[1] + kd[2]) / 3);
          currentHasKd = true;
        }
        return std::nullopt;
      });
  if (e) return *e;
  if (!currentHasKd) return Error{where(currentLine) + "material '" + current + "' has no Kd"};
  if (info.albedo.empty()) return Error{path + ": no materials"};
  return info;
}

struct ObjInfo {
  std::string mtllib;
  int mtllibLine = 0;
  std::vector<std::pair<std::string, int>> usemtl;  // name, line
  size_t faces = 0;
};

// Everything tinyobjloader would accept silently or report without a line number.
Result<ObjInfo> scanObj(const std::string& text, const std::string& path) {
  ObjInfo info;
  long nv = 0;
  long nvt = 0;
  long nvn = 0;
  bool haveMaterial = false;
  const auto where = [&](int line) { return path + ":" + std::to_string(line) + ": "; };
  std::optional<Error> e =
      forEachWordLine(text, [&](int line, const auto& t) -> std::optional<Error> {
        if (t[0] == "v") {
          bool good = t.size() == 4 || t.size() == 5 || t.size() == 7;
          for (size_t k = 1; good && k < t.size(); ++k) good = parseFinite(t[k]).has_value();
          if (!good)
            return Error{where(line) + "vertex must be three finite coordinates, got '" +
                         joinWords(t) + "'"};
          // tinyobjloader keeps coordinates in float, and the BVH needs them finite there.
          for (size_t k = 1; k < 4; ++k)
            if (std::abs(*parseFinite(t[k])) > kMaxMapCoordinateMm)
              return Error{where(line) + "vertex coordinate " + std::string(t[k]) +
                           " out of range (|x|, |y|, |z| <= " + formatNumber(kMaxMapCoordinateMm) +
                           " mm)"};
          ++nv;
        } else if (t[0] == "vt") {
          ++nvt;
        } else if (t[0] == "vn") {
          ++nvn;
        } else if (t[0] == "f") {
          if (!haveMaterial) return Error{where(line) + "face before any 'usemtl'"};
          if (t.size() < 4) return Error{where(line) + "face needs at least 3 vertices"};
          for (size_t k = 1; k < t.size(); ++k) {
            // v, v/vt, v//vn or v/vt/vn; each index 1..count so far, or negative from the end.
            const long counts[3] = {nv, nvt, nvn};
            std::string_view rest = t[k];
            for (int part = 0; part < 3 && !rest.empty(); ++part) {
              const size_t slash = rest.find('/');
              const std::string_view field = rest.substr(0, slash);
              rest = slash == std::string_view::npos ? std::string_view() : rest.substr(slash + 1);
              if (field.empty() && part > 0) continue;
              const std::optional<long> idx = parseInteger(field);
              if (!idx || *idx == 0 || *idx > counts[part] || *idx < -counts[part])
                return Error{where(line) + "face index '" + std::string(t[k]) + "' out of range (" +
                             std::to_string(nv) + " vertices so far)"};
            }
          }
          ++info.faces;
        } else if (t[0] == "usemtl") {
          if (t.size() != 2) return Error{where(line) + "expected 'usemtl NAME'"};
          info.usemtl.emplace_back(std::string(t[1]), line);
          haveMaterial = true;
        } else if (t[0] == "mtllib") {
          if (t.size() != 2) return Error{where(line) + "expected 'mtllib FILE' (one file)"};
          if (!info.mtllib.empty()) return Error{where(line) + "second 'mtllib'"};
          info.mtllib = std::string(t[1]);
          info.mtllibLine = line;
        }
        return std::nullopt;
      });
  if (e) return *e;
  if (info.mtllib.empty()) return Error{path + ": no 'mtllib' line"};
  if (info.faces == 0) return Error{path + ": no faces"};
  return info;
}

}  // namespace

std::optional<std::string> checkSquareSize(double mm) {
  if (mm >= kMinSquareMm && mm <= kMaxSquareMm) return std::nullopt;
  return "a target square must be " + formatNumber(kMinSquareMm) + ".." +
         formatNumber(kMaxSquareMm) + " mm";
}

Result<Scene> loadSceneObj(const std::string& objPath) {
  auto text = readTextFile(objPath, "scene file");
  if (!text) return text.error();
  const auto readMtl = [&](const std::string& mtllib) {
    return readTextFile(dirOf(objPath) + mtllib, "material file");
  };
  return parseSceneObj(*text, objPath, readMtl);
}

Result<Scene> parseSceneObj(const std::string& objText, const std::string& objPath,
                            const MtlReader& readMtl) {
  auto obj = scanObj(objText, objPath);
  if (!obj) return obj.error();
  const std::string mtlPath = dirOf(objPath) + obj->mtllib;
  auto mtlText = readMtl(obj->mtllib);
  if (!mtlText) return mtlText.error();
  auto mtl = scanMtl(*mtlText, mtlPath);
  if (!mtl) return mtl.error();
  for (const auto& [name, line] : obj->usemtl)
    if (!mtl->albedo.count(name))
      return Error{objPath + ":" + std::to_string(line) + ": unknown material '" + name +
                   "' (not in " + obj->mtllib + ")"};

  tinyobj::attrib_t attrib;
  std::vector<tinyobj::shape_t> shapes;
  std::vector<tinyobj::material_t> materials;
  std::string warn, err;
  std::istringstream objStream(objText);
  // The material text already read and checked, so that tinyobjloader reads the same bytes.
  std::istringstream mtlStream(*mtlText);
  tinyobj::MaterialStreamReader mtlReader(mtlStream);
  if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &objStream, &mtlReader, true))
    return Error{objPath + ": " + err.substr(0, err.find('\n'))};

  Scene scene;
  std::vector<std::uint32_t> materialIndex(materials.size());
  for (size_t m = 0; m < materials.size(); ++m) {
    // tinyobjloader takes the rest of a newmtl line as the name, '#' and all, where the scan
    // above drops a trailing comment; a name the two read differently is refused.
    const auto albedo = mtl->albedo.find(materials[m].name);
    if (albedo == mtl->albedo.end())
      return Error{mtlPath + ": material '" + materials[m].name.substr(0, 64) +
                   "' is not a 'newmtl NAME' line as written (a comment after the name?)"};
    materialIndex[m] = std::uint32_t(scene.materials.size());
    scene.materials.push_back({materials[m].name, albedo->second});
  }
  // What tinyobjloader made of the text is checked again, not trusted to match the scan above:
  // it also breaks lines at a lone carriage return, where the scan does not, so the two can
  // count vertices differently.
  scene.vertices.reserve(attrib.vertices.size() / 3);
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3) {
    const Vec3<double> v(attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]);
    if (!v.allFinite() || v.cwiseAbs().maxCoeff() > kMaxMapCoordinateMm)
      return Error{
          objPath + ": vertex " + std::to_string(i / 3 + 1) +
          " is not three coordinates within |x|, |y|, |z| <= " + formatNumber(kMaxMapCoordinateMm) +
          " mm as read (a carriage return inside a "
          "line?)"};
    scene.vertices.push_back(v);
  }
  for (const tinyobj::shape_t& s : shapes) {
    const tinyobj::mesh_t& mesh = s.mesh;
    size_t base = 0;
    for (size_t f = 0; f < mesh.num_face_vertices.size(); ++f) {
      const size_t nfv = mesh.num_face_vertices[f];
      const int mid = mesh.material_ids[f];
      if (nfv == 3 && mid >= 0 && size_t(mid) < materials.size()) {
        SceneTriangle tri;
        for (int k = 0; k < 3; ++k) {
          const int index = mesh.indices[base + k].vertex_index;
          if (index < 0 || std::size_t(index) >= scene.vertices.size())
            return Error{objPath + ": a face refers to vertex " + std::to_string(index + 1) +
                         " of " + std::to_string(scene.vertices.size()) +
                         " as read (a carriage return inside a line?)"};
          tri.v[k] = std::uint32_t(index);
        }
        tri.material = materialIndex[size_t(mid)];
        scene.triangles.push_back(tri);
      }
      base += nfv;
    }
  }
  if (scene.triangles.empty()) return Error{objPath + ": no faces"};
  return scene;
}

Result<std::vector<Landmark>> parseLandmarks(const std::string& text, const std::string& name) {
  std::vector<Landmark> out;
  std::map<int, int> seen;  // id -> line
  std::istringstream in(text);
  int n = 0;
  size_t columns = 0;  // 4, or 6 with the target's square size; 0 before the header
  for (std::string line; std::getline(in, line);) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (columns == 0) {
      if (line == kLandmarksHeader)
        columns = 4;
      else if (line == kLandmarksSizedHeader)
        columns = 6;
      else
        return Error{name + ":" + std::to_string(n) + ": header must be '" + kLandmarksHeader +
                     "' or '" + kLandmarksSizedHeader + "'"};
      continue;
    }
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = name + ":" + std::to_string(n) + ": ";
    const size_t comma = line.find(',');
    std::string idText = line.substr(0, comma);
    while (!idText.empty() && (idText.back() == ' ' || idText.back() == '\t')) idText.pop_back();
    while (!idText.empty() && (idText.front() == ' ' || idText.front() == '\t')) idText.erase(0, 1);
    const std::optional<long> id = parseInteger(idText);
    if (comma == std::string::npos || !id || *id < 0 || *id > kMaxLandmarkId)
      return Error{where + "landmark id '" + idText + "' must be an integer 0.." +
                   std::to_string(kMaxLandmarkId)};
    double values[5];
    std::string reason;
    if (!parseNumberList(std::string_view(line).substr(comma + 1), ',',
                         std::span<double>(values, columns - 1), &reason))
      return Error{where + "landmark " + idText + ": " + reason + " (expected " +
                   (columns == 4 ? kLandmarksHeader : kLandmarksSizedHeader) + " in mm)"};
    if (const auto it = seen.find(int(*id)); it != seen.end())
      return Error{where + "duplicate landmark id " + idText + " (first on line " +
                   std::to_string(it->second) + ")"};
    if (out.size() == kMaxMapLandmarks)
      return Error{where + "landmark " + idText + ": a map holds at most " +
                   std::to_string(kMaxMapLandmarks) + " landmarks"};
    for (int k = 0; k < 3; ++k)
      if (std::abs(values[k]) > kMaxMapCoordinateMm)
        return Error{where + "landmark " + idText + ": coordinate " + formatNumber(values[k]) +
                     " out of range (|x|, |y|, |z| <= " + formatNumber(kMaxMapCoordinateMm) +
                     " mm)"};
    Landmark l{int(*id), Vec3<double>(values[0], values[1], values[2])};
    if (columns == 6) {
      const char* keys[2] = {"square_w", "square_h"};
      for (int k = 0; k < 2; ++k)
        if (const auto bad = checkSquareSize(values[3 + k]))
          return Error{where + "landmark " + idText + ": " + keys[k] + " = " +
                       formatNumber(values[3 + k]) + ": " + *bad};
      l.squareWidthMm = values[3];
      l.squareHeightMm = values[4];
    }
    seen[int(*id)] = n;
    out.push_back(l);
  }
  if (columns == 0)
    return Error{name + ": empty file (expected the header '" + kLandmarksHeader + "' or '" +
                 kLandmarksSizedHeader + "')"};
  if (out.empty()) return Error{name + ": no landmarks"};
  return out;
}

Result<std::vector<Landmark>> loadLandmarks(const std::string& path) {
  auto text = readTextFile(path, "landmarks file");
  if (!text) return text.error();
  return parseLandmarks(*text, path);
}

std::string formatLandmarks(const std::vector<Landmark>& landmarks) {
  const bool sized =
      !landmarks.empty() && std::all_of(landmarks.begin(), landmarks.end(), [](const Landmark& l) {
        return l.squareWidthMm > 0 && l.squareHeightMm > 0;
      });
  std::string out = sized ? "id,x,y,z,square_w,square_h\n" : "id,x,y,z\n";
  char line[160];
  for (const Landmark& l : landmarks) {
    std::snprintf(line, sizeof line, "%d,%.3f,%.3f,%.3f", l.id, l.position.x(), l.position.y(),
                  l.position.z());
    out += line;
    if (sized) {
      std::snprintf(line, sizeof line, ",%.3f,%.3f", l.squareWidthMm, l.squareHeightMm);
      out += line;
    }
    out += '\n';
  }
  return out;
}

namespace {

std::string withSlash(const std::string& dir) {
  return dir.empty() || dir.back() == '/' ? dir : dir + "/";
}

bool exists(const std::string& path) {
  std::error_code ignored;
  return std::filesystem::exists(path, ignored);
}

// The floor plan's path when the folder is a floor-plan map, "" when it is an OBJ map; an
// error when it holds both kinds.
Result<std::string> floorPlanOf(const std::string& base) {
  const std::string plan = base + kFloorPlanFile;
  if (!exists(plan)) return std::string();
  if (exists(base + "scene.obj"))
    return Error{plan +
                 ": the folder also has scene.obj; a map is either a floor plan (with, "
                 "once surveyed, its landmarks.csv) or scene.obj + landmarks.csv"};
  return plan;
}

// A floor-plan map whose folder also has landmarks.csv (written by `syclop map survey`): the
// landmark positions come from that file, which must name exactly the floor plan's landmarks;
// the scene keeps the targets where the plan put them (it serves occlusion and simulation).
Result<Map> loadSurveyedFloorPlan(const std::string& plan, const std::string& base) {
  auto map = loadFloorPlan(plan);
  if (!map) return map.error();
  const std::string csv = base + "landmarks.csv";
  if (!exists(csv)) return map;
  auto surveyed = loadLandmarks(csv);
  if (!surveyed) return surveyed.error();
  for (const Landmark& s : *surveyed)
    if (std::none_of(map->landmarks.begin(), map->landmarks.end(),
                     [&](const Landmark& l) { return l.id == s.id; }))
      return Error{csv + ": landmark " + std::to_string(s.id) + " is not in " + plan};
  for (Landmark& l : map->landmarks) {
    const auto it = std::find_if(surveyed->begin(), surveyed->end(),
                                 [&](const Landmark& s) { return s.id == l.id; });
    if (it == surveyed->end())
      return Error{csv + ": landmark " + std::to_string(l.id) + " of " + plan + " is missing"};
    l.position = it->position;
  }
  return map;
}

}  // namespace

Result<Map> loadMap(const std::string& dir) {
  const std::string base = withSlash(dir);
  auto plan = floorPlanOf(base);
  if (!plan) return plan.error();
  if (!plan->empty()) return loadSurveyedFloorPlan(*plan, base);
  auto scene = loadSceneObj(base + "scene.obj");
  if (!scene) return scene.error();
  auto landmarks = loadLandmarks(base + "landmarks.csv");
  if (!landmarks) return landmarks.error();
  return Map{std::move(*scene), std::move(*landmarks)};
}

Result<std::vector<Landmark>> loadMapLandmarks(const std::string& dir) {
  const std::string base = withSlash(dir);
  auto plan = floorPlanOf(base);
  if (!plan) return plan.error();
  if (plan->empty()) return loadLandmarks(base + "landmarks.csv");
  auto map = loadSurveyedFloorPlan(*plan, base);
  if (!map) return map.error();
  return std::move(map->landmarks);
}

}  // namespace syclop
