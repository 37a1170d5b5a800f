#include "core/scene/obj.h"

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <unordered_map>

namespace cl {

namespace {

/// tinyobjloader keeps the corner count of a face in an unsigned char.
constexpr size_t k_max_face_corners = 255;

struct Token {
    std::string_view text;
    int col = 0; ///< 1-based byte column
};

/// Whitespace-separated tokens of one line; a token starting with '#' ends the line.
std::vector<Token> tokenize(std::string_view line) {
    std::vector<Token> out;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
            ++i;
        if (i >= line.size() || line[i] == '#') break;
        const size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t')
            ++i;
        out.push_back({line.substr(start, i - start), int(start) + 1});
    }
    return out;
}

/// One face as the scanner saw it, for triangulation messages and the cross-check with
/// tinyobjloader's output.
struct FaceInfo {
    int line = 0;
    size_t corners = 0;
};

/// What the strict pre-scan learned about the file.
struct ScanResult {
    size_t positions = 0, normals = 0, texcoords = 0;
    std::vector<FaceInfo> faces;
    bool corners_have_normals = false;
    bool corners_have_uvs = false;
    std::vector<Diagnostic> warnings;
};

class Scanner {
  public:
    Scanner(const std::string& display, int64_t max_triangles)
        : m_display(display), m_max_triangles(max_triangles) {}

    Expected<ScanResult> scan(std::string_view text) {
        int line_no = 0;
        size_t pos = 0;
        while (pos <= text.size()) {
            // Line ends as tinyobjloader's safeGetline sees them: "\n", "\r\n" or a lone "\r".
            size_t end = pos;
            while (end < text.size() && text[end] != '\n' && text[end] != '\r')
                ++end;
            ++line_no;
            const std::string_view line = text.substr(pos, end - pos);
            if (auto d = scan_line(line, line_no)) return *d;
            if (end >= text.size()) break;
            pos = end +
                  ((text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ? 2 : 1);
        }
        m_result.corners_have_normals = m_with_normal.known();
        m_result.corners_have_uvs = m_with_uv.known();
        return std::move(m_result);
    }

  private:
    SourceLoc at(int line, int col) const { return SourceLoc{m_display, line, col}; }

    void warn_once(const std::string& what, int line, int col, std::string message) {
        if (!m_warned.insert(what).second) return;
        m_result.warnings.push_back(make_error(at(line, col), std::move(message)));
    }

    std::optional<Diagnostic> scan_line(std::string_view line, int line_no) {
        if (!line.empty() && line.back() == '\\')
            return make_error(at(line_no, int(line.size())),
                              "line continuation with '\\' is not supported");
        const std::vector<Token> tokens = tokenize(line);
        if (tokens.empty()) return std::nullopt;
        const std::string_view kw = tokens[0].text;
        if (kw == "v")
            return numbers(tokens, line_no, 3, 7, "vertex position 'v'", &m_result.positions);
        if (kw == "vn") {
            if (auto d = numbers(tokens, line_no, 3, 3, "vertex normal 'vn'", &m_result.normals))
                return d;
            if (m_last_values == Vec3(0))
                return make_error(at(line_no, tokens[0].col), "vertex normal has zero length");
            return std::nullopt;
        }
        if (kw == "vt")
            return numbers(tokens, line_no, 1, 3, "texture coordinate 'vt'", &m_result.texcoords);
        if (kw == "f") return face(tokens, line_no);
        if (kw == "o" || kw == "g" || kw == "s") return std::nullopt; // grouping: no geometry
        if (kw == "mtllib" || kw == "usemtl") {
            warn_once("materials", line_no, tokens[0].col,
                      fmt::format("'{}' ignored: materials come from the scene file, OBJ "
                                  "materials are not read",
                                  kw));
            return std::nullopt;
        }
        if (kw == "l" || kw == "p") {
            warn_once(std::string(kw), line_no, tokens[0].col,
                      fmt::format("'{}' ignored: lines and points are not rendered", kw));
            return std::nullopt;
        }
        warn_once("kw:" + std::string(kw), line_no, tokens[0].col,
                  fmt::format("unsupported OBJ statement '{}' ignored", kw));
        return std::nullopt;
    }

    /// Checks the numbers of a v, vn or vt line: each token whole, decimal, finite and
    /// representable as float (meshes are stored in float: a larger value would become
    /// infinite there). The first three values are kept in m_last_values.
    std::optional<Diagnostic> numbers(const std::vector<Token>& tokens, int line_no, size_t min,
                                      size_t max, const char* what, size_t* count) {
        m_last_values = Vec3(0);
        const size_t n = tokens.size() - 1;
        if (n < min)
            return make_error(at(line_no, tokens[0].col),
                              fmt::format("{} needs at least {} numbers, got {}", what, min, n));
        if (n > max)
            return make_error(at(line_no, tokens[max + 1].col),
                              fmt::format("{} takes at most {} numbers, got {}", what, max, n));
        for (size_t i = 1; i < tokens.size(); ++i) {
            const Token& t = tokens[i];
            std::string_view s = t.text;
            if (!s.empty() && s[0] == '+') s.remove_prefix(1);
            double v = 0;
            auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
            const bool whole = ptr == s.data() + s.size();
            if (ec == std::errc::result_out_of_range && whole) {
                // from_chars reports overflow and underflow alike; strtod tells them apart
                // (an underflow is a legitimate tiny coordinate and reads as ~0).
                v = std::strtod(std::string(s).c_str(), nullptr);
                if (std::isinf(v))
                    return make_error(at(line_no, t.col),
                                      fmt::format("{}: '{}' is not finite", what, t.text));
                ec = std::errc();
            }
            if (ec != std::errc() || !whole)
                return make_error(at(line_no, t.col),
                                  fmt::format("{}: '{}' is not a number", what, t.text));
            if (!std::isfinite(v))
                return make_error(at(line_no, t.col),
                                  fmt::format("{}: '{}' is not finite", what, t.text));
            if (std::fabs(v) > double(std::numeric_limits<float>::max()))
                return make_error(at(line_no, t.col),
                                  fmt::format("{}: '{}' does not fit in a float (meshes are "
                                              "stored in float)",
                                              what, t.text));
            if (i <= 3) m_last_values[int(i) - 1] = v;
        }
        ++*count;
        return std::nullopt;
    }

    /// Resolves one OBJ index (1-based, or negative = relative to the end) against `count`
    /// elements defined so far.
    std::optional<Diagnostic> index(std::string_view s, int line_no, int col, size_t count,
                                    const char* what) {
        long long v = 0;
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        if (ec != std::errc() || ptr != s.data() + s.size())
            return make_error(at(line_no, col),
                              fmt::format("{} index '{}' is not an integer", what, s));
        if (v == 0)
            return make_error(
                at(line_no, col),
                fmt::format("{} index 0 is not valid (OBJ indices start at 1)", what));
        const long long n = static_cast<long long>(count);
        const long long resolved = v > 0 ? v - 1 : n + v;
        if (resolved < 0 || resolved >= n)
            return make_error(
                at(line_no, col),
                fmt::format("{} index {} is out of range: {} defined so far", what, v, n));
        return std::nullopt;
    }

    /// Records whether a corner has a normal (uv); mixing corners with and without one would
    /// leave some corners without the attribute, so it is an error at the later kind.
    std::optional<Diagnostic> consistent(bool has, SourceLoc here, SourceLoc& with,
                                         SourceLoc& without, const char* attribute) {
        SourceLoc& mine = has ? with : without;
        if (!mine.known()) mine = here;
        if (with.known() && without.known()) {
            const SourceLoc& other = has ? without : with;
            Diagnostic d = make_error(
                here, has ? fmt::format("face corner has a {0} but an earlier one has none: give "
                                        "a {0} on every corner or on none",
                                        attribute)
                          : fmt::format("face corner has no {0} but an earlier one has one: give "
                                        "a {0} on every corner or on none",
                                        attribute));
            d.notes.push_back(fmt::format("the earlier corner is at {}:{}:{}", other.file,
                                          other.line, other.col));
            return d;
        }
        return std::nullopt;
    }

    std::optional<Diagnostic> face(const std::vector<Token>& tokens, int line_no) {
        const size_t corners = tokens.size() - 1;
        if (corners < 3)
            return make_error(at(line_no, tokens[0].col),
                              fmt::format("face needs at least 3 corners, got {}", corners));
        if (corners > k_max_face_corners)
            return make_error(at(line_no, tokens[0].col),
                              fmt::format("face has {} corners; at most {} are supported", corners,
                                          k_max_face_corners));
        for (size_t i = 1; i < tokens.size(); ++i) {
            const Token& t = tokens[i];
            // v, v/vt, v//vn or v/vt/vn
            std::array<std::string_view, 3> part{};
            size_t nparts = 0, start = 0;
            for (size_t k = 0; k <= t.text.size(); ++k) {
                if (k == t.text.size() || t.text[k] == '/') {
                    if (nparts == 3)
                        return make_error(at(line_no, t.col),
                                          fmt::format("malformed face corner '{}'", t.text));
                    part[nparts++] = t.text.substr(start, k - start);
                    start = k + 1;
                }
            }
            const bool bad_shape = part[0].empty() || (nparts == 2 && part[1].empty()) ||
                                   (nparts == 3 && part[2].empty());
            if (bad_shape)
                return make_error(at(line_no, t.col),
                                  fmt::format("malformed face corner '{}' (expected v, v/vt, v//vn "
                                              "or v/vt/vn)",
                                              t.text));
            if (auto d = index(part[0], line_no, t.col, m_result.positions, "vertex")) return d;
            const bool has_uv = nparts >= 2 && !part[1].empty();
            const bool has_n = nparts == 3;
            if (has_uv)
                if (auto d =
                        index(part[1], line_no, t.col, m_result.texcoords, "texture coordinate"))
                    return d;
            if (has_n)
                if (auto d = index(part[2], line_no, t.col, m_result.normals, "normal")) return d;
            if (auto d = consistent(has_n, at(line_no, t.col), m_with_normal, m_without_normal,
                                    "normal"))
                return d;
            if (auto d = consistent(has_uv, at(line_no, t.col), m_with_uv, m_without_uv,
                                    "texture coordinate"))
                return d;
        }
        m_triangles += int64_t(corners) - 2;
        if (m_triangles > m_max_triangles)
            return make_error(at(line_no, tokens[0].col),
                              fmt::format("this face brings the mesh to {} triangles: over the "
                                          "limit of {}",
                                          m_triangles, m_max_triangles));
        m_result.faces.push_back({line_no, corners});
        return std::nullopt;
    }

    std::string m_display;
    int64_t m_max_triangles = 0;
    int64_t m_triangles = 0; ///< after triangulation, so far
    ScanResult m_result;
    std::set<std::string> m_warned;
    SourceLoc m_with_normal, m_without_normal, m_with_uv, m_without_uv;
    Vec3 m_last_values{0, 0, 0};
};

/// Triangulates one polygon (corner positions p, in order) by ear clipping in the plane of
/// its Newell normal, preferring the ear with the shortest new diagonal (for a quad this is
/// the usual shorter-diagonal split). Returns corner indices, 3 per triangle, in the winding of
/// the polygon; false when the polygon has no ear left (self-intersecting), in which case the
/// rest is fanned.
bool triangulate_polygon(const std::vector<Vec3>& p, std::vector<size_t>& out) {
    const size_t n = p.size();
    if (n == 3) {
        out.insert(out.end(), {0, 1, 2});
        return true;
    }
    // Newell's method: robust plane normal of a (possibly non-planar) polygon.
    Vec3 normal{0, 0, 0};
    for (size_t i = 0; i < n; ++i) {
        const Vec3& a = p[i];
        const Vec3& b = p[(i + 1) % n];
        normal.x += (a.y - b.y) * (a.z + b.z);
        normal.y += (a.z - b.z) * (a.x + b.x);
        normal.z += (a.x - b.x) * (a.y + b.y);
    }
    const Vec3 an = vabs(normal);
    const int drop = an.x >= an.y && an.x >= an.z ? 0 : (an.y >= an.z ? 1 : 2);
    const int ax = (drop + 1) % 3, ay = (drop + 2) % 3;
    // The (ax, ay) projection keeps the polygon counter-clockwise iff normal[drop] > 0.
    const double orient = normal[drop] >= 0 ? 1.0 : -1.0;
    auto cross2 = [&](const Vec3& o, const Vec3& a, const Vec3& b) {
        return orient * ((a[ax] - o[ax]) * (b[ay] - o[ay]) - (a[ay] - o[ay]) * (b[ax] - o[ax]));
    };
    std::vector<size_t> ring(n);
    for (size_t i = 0; i < n; ++i)
        ring[i] = i;
    bool ok = true;
    while (ring.size() > 3) {
        const size_t m = ring.size();
        size_t best = m;
        double best_len = std::numeric_limits<double>::infinity();
        for (size_t k = 0; k < m; ++k) {
            const size_t i0 = ring[(k + m - 1) % m], i1 = ring[k], i2 = ring[(k + 1) % m];
            if (cross2(p[i0], p[i1], p[i2]) <= 0) continue; // reflex or degenerate corner
            bool inside = false;
            for (size_t q = 0; q < m && !inside; ++q) {
                const size_t j = ring[q];
                if (j == i0 || j == i1 || j == i2) continue;
                if (p[j] == p[i0] || p[j] == p[i1] || p[j] == p[i2]) continue;
                inside = cross2(p[i0], p[i1], p[j]) >= 0 && cross2(p[i1], p[i2], p[j]) >= 0 &&
                         cross2(p[i2], p[i0], p[j]) >= 0;
            }
            if (inside) continue;
            const double len = length_squared(p[i2] - p[i0]);
            if (len < best_len) {
                best_len = len;
                best = k;
            }
        }
        if (best == m) {
            ok = false;
            break;
        }
        out.insert(out.end(), {ring[(best + m - 1) % m], ring[best], ring[(best + 1) % m]});
        ring.erase(ring.begin() + std::ptrdiff_t(best));
    }
    if (ring.size() == 3) {
        out.insert(out.end(), {ring[0], ring[1], ring[2]});
    } else {
        for (size_t k = 1; k + 1 < ring.size(); ++k)
            out.insert(out.end(), {ring[0], ring[k], ring[k + 1]});
    }
    return ok;
}

struct CornerKey {
    int v, vt, vn;
    bool operator==(const CornerKey&) const = default;
};
struct CornerHash {
    size_t operator()(const CornerKey& k) const {
        // Mix with distinct odd multipliers; collisions only cost a comparison.
        return size_t(k.v) * 0x9E3779B97F4A7C15ull ^ size_t(k.vt + 1) * 0xC2B2AE3D27D4EB4Full ^
               size_t(k.vn + 1) * 0x165667B19E3779F9ull;
    }
};

/// The file-size limit, for text in memory and files on disk alike.
std::optional<Diagnostic> over_size(uint64_t size, const std::string& display,
                                    const ObjLimits& limits) {
    if (size <= uint64_t(limits.max_bytes)) return std::nullopt;
    return make_error(
        SourceLoc{display, 0, 0},
        fmt::format("mesh is {} bytes: over the limit of {} bytes", size, limits.max_bytes));
}

/// The scanner and tinyobjloader must agree on what the file holds, or our line numbers and
/// range checks would describe a different mesh than the one returned; and tinyobjloader's own
/// number parser, less exact than from_chars, must not have rounded a value the scanner
/// accepted (just below FLT_MAX) to infinity.
Status check_agreement(const tinyobj::ObjReader& reader, const ScanResult& scan,
                       const std::string& display) {
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    const size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3,
                 nt = attrib.texcoords.size() / 2;
    size_t faces = 0;
    for (const auto& s : reader.GetShapes())
        faces += s.mesh.num_face_vertices.size();
    if (nv != scan.positions || nn != scan.normals || nt != scan.texcoords ||
        faces != scan.faces.size())
        return make_error(
            SourceLoc{display, 0, 0},
            fmt::format("tinyobjloader read {} positions, {} normals, {} uvs, {} faces "
                        "but the validator counted {}, {}, {}, {}",
                        nv, nn, nt, faces, scan.positions, scan.normals, scan.texcoords,
                        scan.faces.size()));

    for (const auto* values : {&attrib.vertices, &attrib.normals, &attrib.texcoords})
        for (const float x : *values)
            if (!std::isfinite(x))
                return make_error(SourceLoc{display, 0, 0}, "non-finite value after parsing");
    return Ok{};
}

// Long on purpose: the face loop and its corner lambda share the corner remap table, the
// scan's face lines and tinyobjloader's arrays; apart they would pass all of them around.
/// parse_obj on text already held in a std::string (tinyobjloader takes one; no extra copy).
Expected<ObjMesh> parse_obj_text(const std::string& text, const std::string& display,
                                 const ObjLimits& limits) {
    Scanner scanner(display, limits.max_triangles);
    Expected<ScanResult> scanned = scanner.scan(text);
    if (!scanned) return scanned.error();
    ScanResult& scan = *scanned;

    tinyobj::ObjReaderConfig config;
    config.triangulate = false; // we triangulate (tinyobjloader's ear clipper may drop triangles)
    config.vertex_color = false;
    tinyobj::ObjReader reader;
    // ParseFromString never opens a file: `mtllib` reads the (empty) material text instead.
    if (!reader.ParseFromString(text, std::string(), config)) {
        std::string err = reader.Error();
        while (!err.empty() && (err.back() == '\n' || err.back() == '\r'))
            err.pop_back();
        return make_error(SourceLoc{display, 0, 0}, "tinyobjloader: " + err);
    }
    const tinyobj::attrib_t& attrib = reader.GetAttrib();
    const size_t nv = attrib.vertices.size() / 3, nn = attrib.normals.size() / 3,
                 nt = attrib.texcoords.size() / 2;
    if (Status s = check_agreement(reader, scan, display); !s) return s.error();

    ObjMesh out;
    out.warnings = std::move(scan.warnings);
    TriangleMesh& mesh = out.mesh;
    std::unordered_map<CornerKey, uint32_t, CornerHash> remap;
    auto position = [&](int i) {
        return Vec3(attrib.vertices[3 * size_t(i)], attrib.vertices[3 * size_t(i) + 1],
                    attrib.vertices[3 * size_t(i) + 2]);
    };
    auto corner = [&](const tinyobj::index_t& ix, int line) -> Expected<uint32_t> {
        const bool bad_v = ix.vertex_index < 0 || size_t(ix.vertex_index) >= nv;
        const bool bad_n =
            scan.corners_have_normals && (ix.normal_index < 0 || size_t(ix.normal_index) >= nn);
        const bool bad_t =
            scan.corners_have_uvs && (ix.texcoord_index < 0 || size_t(ix.texcoord_index) >= nt);
        if (bad_v || bad_n || bad_t)
            return make_error(SourceLoc{display, line, 1}, "face index out of range");
        const CornerKey key{ix.vertex_index, scan.corners_have_uvs ? ix.texcoord_index : -1,
                            scan.corners_have_normals ? ix.normal_index : -1};
        const auto [it, inserted] = remap.try_emplace(key, uint32_t(mesh.positions.size()));
        if (inserted) {
            mesh.positions.push_back(Vec3f(position(ix.vertex_index)));
            if (scan.corners_have_normals) {
                const size_t k = 3 * size_t(ix.normal_index);
                const Vec3 n(attrib.normals[k], attrib.normals[k + 1], attrib.normals[k + 2]);
                mesh.normals.push_back(Vec3f(normalize(n)));
            }
            if (scan.corners_have_uvs) {
                const size_t k = 2 * size_t(ix.texcoord_index);
                mesh.uvs.push_back(Vec2f(attrib.texcoords[k], attrib.texcoords[k + 1]));
            }
        }
        return it->second;
    };

    size_t face_no = 0;
    std::vector<Vec3> polygon;
    std::vector<size_t> tri;
    for (const auto& shape : reader.GetShapes()) {
        size_t base = 0;
        for (const unsigned char fv : shape.mesh.num_face_vertices) {
            const FaceInfo& info = scan.faces[face_no++];
            if (fv != info.corners)
                return make_error(SourceLoc{display, info.line, 1},
                                  fmt::format("tinyobjloader read {} corners, the validator {}",
                                              int(fv), info.corners));
            polygon.clear();
            for (size_t k = 0; k < fv; ++k) {
                const int vi = shape.mesh.indices[base + k].vertex_index;
                if (vi < 0 || size_t(vi) >= nv)
                    return make_error(SourceLoc{display, info.line, 1}, "face index out of range");
                polygon.push_back(position(vi));
            }
            tri.clear();
            if (!triangulate_polygon(polygon, tri))
                out.warnings.push_back(make_error(
                    SourceLoc{display, info.line, 1},
                    "polygon has no ear (self-intersecting?): the rest of it was fanned"));
            for (const size_t k : tri) {
                Expected<uint32_t> idx = corner(shape.mesh.indices[base + k], info.line);
                if (!idx) return idx.error();
                mesh.indices.push_back(*idx);
            }
            base += fv;
        }
    }
    if (mesh.indices.empty())
        return make_error(SourceLoc{display, 0, 0}, "mesh has no faces ('f' lines)");
    return out;
}

} // namespace

Expected<ObjMesh> parse_obj(std::string_view text, const std::string& display,
                            const ObjLimits& limits) {
    if (auto d = over_size(text.size(), display, limits)) return *d;
    return parse_obj_text(std::string(text), display, limits);
}

Expected<ObjMesh> load_obj(const std::filesystem::path& file, const std::string& display,
                           const ObjLimits& limits) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) return io_error(display, fmt::format("cannot read mesh file: {}", ec.message()));
    // From the size on disk, before reading a byte; the text is read into one string.
    if (auto d = over_size(size, display, limits)) return *d;
    std::ifstream in(file, std::ios::binary);
    if (!in) return io_error(display, "cannot open mesh file");
    std::string text(size, '\0');
    in.read(text.data(), std::streamsize(size));
    if (in.bad() || in.gcount() != std::streamsize(size))
        return io_error(display, "cannot read mesh file");
    return parse_obj_text(text, display, limits);
}

} // namespace cl
