// Every document the repository cites must be in the repository: a user who clones it has to be
// able to follow each reference. Scans the tracked text files (sources, CMake, scenes, tests,
// docs) for
// - a `.md` path that resolves neither from the root nor from the citing file's folder,
// - a section named in quotes right after a `.md` path without a heading starting with that name,
//   or a "principle N" / "section N" right after it without that numbered item or heading,
// - a reference outside the repository (a shared folder beside it, an absolute path of the
//   development machine) or to
//   an unnamed "sheet" (the old lecture/recipe sheets that never shipped),
// - a stiff-case ID (RZ-, RT-, RAD-, SM-, SV-) without its row in scenes/stress/STIFF-CASES.md,
//   and a test named in that file that does not exist.
// The first tests feed known-bad text to the scanner, so the repository checks can fail.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path k_root = CL_SOURCE_DIR;

struct Finding {
    std::string where; ///< "file:line"
    std::string what;
};

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// Text files of the repository: everything but build trees, .git and binary assets.
std::vector<fs::path> text_files() {
    static const std::set<std::string> exts = {".h",   ".cpp",  ".in",    ".toml", ".md",
                                               ".py",  ".txt",  ".cmake", ".json", ".sh",
                                               ".yml", ".yaml", ".dict",  ".supp"};
    std::vector<fs::path> out;
    for (auto it = fs::recursive_directory_iterator(k_root);
         it != fs::recursive_directory_iterator(); ++it) {
        const std::string name = it->path().filename().string();
        if (it->is_directory() && (name == ".git" || name.rfind("build", 0) == 0)) {
            it.disable_recursion_pending();
            continue;
        }
        if (it->is_regular_file() && exts.count(it->path().extension().string()))
            out.push_back(it->path());
    }
    return out;
}

/// The heading texts of a Markdown file ("## Lights — ..." gives "Lights — ...").
std::vector<std::string> headings(const std::string& text) {
    static const std::regex heading(R"(^#+\s+(.*)$)");
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::smatch m;
        if (std::regex_match(line, m, heading)) out.push_back(m[1]);
    }
    return out;
}

/// The stiff-case IDs with a row in scenes/stress/STIFF-CASES.md ("| RZ-4 | ...").
std::set<std::string> stiff_rows(const std::string& text) {
    static const std::regex row(R"(^\| ((?:RZ|RT|RAD|SM|SV)-[0-9]+) \|)");
    std::set<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::smatch m;
        if (std::regex_search(line, m, row)) out.insert(m[1]);
    }
    return out;
}

/// Where a cited path resolves: from the root, or from the citing file's folder.
bool resolves(const fs::path& citing_dir, const std::string& cited) {
    return fs::exists(k_root / cited) || fs::exists(citing_dir / cited);
}

fs::path resolve(const fs::path& citing_dir, const std::string& cited) {
    return fs::exists(k_root / cited) ? k_root / cited : citing_dir / cited;
}

/// Whether a Markdown file has item `n` of a numbered citation: "principle N" is a numbered list
/// line "N. ...", "section N" a heading starting with "N" ("## 5. Lights", "## 5 Lights").
bool has_numbered(const fs::path& md, const std::string& kind, const std::string& n) {
    const std::regex item(kind == "principle" ? "^" + n + R"(\. )" : R"(^#+\s+)" + n + R"(\b)");
    std::istringstream in(slurp(md));
    for (std::string line; std::getline(in, line);)
        if (std::regex_search(line, item)) return true;
    return false;
}

bool heading_starts_with(const fs::path& md, const std::string& section) {
    static std::map<fs::path, std::vector<std::string>> cache; // each cited file read once
    auto it = cache.find(md);
    if (it == cache.end()) it = cache.emplace(md, headings(slurp(md))).first;
    for (const std::string& h : it->second)
        if (h.rfind(section, 0) == 0) return true;
    return false;
}

/// Findings in one line of a file in `dir` (`where` is its "file:line"); `ids` are the stiff
/// rows, empty to skip the ID check.
void scan_line(const std::string& line, const fs::path& dir, const std::string& where,
               const std::set<std::string>& ids, std::vector<Finding>& out) {
    static const std::regex md(R"(([A-Za-z0-9_./-]*[A-Za-z0-9_-]\.md)\b(?:,? (["'])([^"']+)\2|,? )"
                               R"((principle|section) ([0-9]+)\b)?)");
    static const std::regex url(R"(https?://\S+)");
    static const std::regex outside(R"(\.\./shared\b|/wor[k]/)");
    static const std::regex sheet(R"(\bsheet[ -][0-9])");
    static const std::regex id(R"(\b(?:RZ|RT|RAD|SM|SV)-[0-9]+\b)");
    // std::regex is slow: each pattern runs only on lines that contain its fixed part.
    const auto has = [&](const char* s) { return line.find(s) != std::string::npos; };
    const bool maybe_id =
        !ids.empty() && (has("RZ-") || has("RT-") || has("RAD-") || has("SM-") || has("SV-"));
    if (!has(".md") && !has("shared") && !has("/wor") && !has("sheet") && !maybe_id) return;
    const std::string no_urls = has("://") ? std::regex_replace(line, url, " ") : line;
    if (has(".md"))
        for (std::sregex_iterator it(no_urls.begin(), no_urls.end(), md), end; it != end; ++it) {
            const std::string cited = (*it)[1];
            if (!resolves(dir, cited))
                out.push_back({where, "cites " + cited + ", which is not in the repository"});
            else if ((*it)[3].matched && !heading_starts_with(resolve(dir, cited), (*it)[3]))
                out.push_back({where, "cites section \"" + (*it)[3].str() + "\" of " + cited +
                                          ", which has no such heading"});
            else if ((*it)[4].matched && !has_numbered(resolve(dir, cited), (*it)[4], (*it)[5]))
                out.push_back({where, "cites " + (*it)[4].str() + " " + (*it)[5].str() + " of " +
                                          cited + ", which has none"});
        }
    if (std::regex_search(no_urls, outside))
        out.push_back({where, "refers outside the repository"});
    if (std::regex_search(no_urls, sheet))
        out.push_back({where, "cites a \"sheet\" that is not in the repository"});
    if (!maybe_id) return;
    for (std::sregex_iterator it(no_urls.begin(), no_urls.end(), id), end; it != end; ++it)
        if (!ids.count(it->str()))
            out.push_back({where, "cites stiff case " + it->str() +
                                      ", which has no row in scenes/stress/STIFF-CASES.md"});
}

std::vector<Finding> scan_text(const std::string& text, const fs::path& file,
                               const std::set<std::string>& ids) {
    std::vector<Finding> out;
    const std::string name = fs::relative(file, k_root).string() + ":";
    std::istringstream in(text);
    int n = 0;
    for (std::string line; std::getline(in, line);)
        scan_line(line, file.parent_path(), name + std::to_string(++n), ids, out);
    return out;
}

std::set<std::string> repo_stiff_rows() {
    return stiff_rows(slurp(k_root / "scenes/stress/STIFF-CASES.md"));
}

std::string describe(const std::vector<Finding>& findings) {
    std::string s;
    for (const Finding& f : findings)
        s += f.where + ": " + f.what + "\n";
    return s;
}

// A file that would sit in the repository's root: relative citations resolve from there.
const fs::path k_probe = k_root / "probe.cpp";

// Assembled at run time, so this file itself cites none of them.
std::string md(const std::string& stem) {
    return stem + ".md";
}

} // namespace

TEST(CitationScanner, MissingMarkdownIsAFinding) {
    const auto f = scan_text("// see " + md("DESIGN") + " section 5\n", k_probe, {});
    ASSERT_EQ(f.size(), 1u) << describe(f);
    EXPECT_NE(f[0].what.find(md("DESIGN")), std::string::npos);
    EXPECT_EQ(f[0].where, "probe.cpp:1");
}

TEST(CitationScanner, ExistingMarkdownAndItsSectionsPass) {
    const std::string ok =
        "// scenes/FORMAT.md \"Lights\", oracles/CONVENTIONS.md 'EEVEE lights', ARCHITECTURE.md\n";
    EXPECT_TRUE(scan_text(ok, k_probe, {}).empty()) << describe(scan_text(ok, k_probe, {}));
}

TEST(CitationScanner, NumberedPrinciplesAndSectionsMustExist) {
    const std::string arch = md("ARCHITECTURE");
    EXPECT_TRUE(scan_text("// " + arch + " principle 7\n", k_probe, {}).empty());
    const auto f = scan_text("// " + arch + " principle 70\n", k_probe, {});
    ASSERT_EQ(f.size(), 1u) << describe(f);
    EXPECT_NE(f[0].what.find("principle 70"), std::string::npos);
    EXPECT_EQ(scan_text("// " + arch + ", section 9\n", k_probe, {}).size(), 1u);
}

TEST(CitationScanner, UnknownSectionIsAFinding) {
    const auto f = scan_text("# scenes/FORMAT.md \"Cameras\"\n", k_probe, {});
    ASSERT_EQ(f.size(), 1u) << describe(f);
    EXPECT_NE(f[0].what.find("Cameras"), std::string::npos);
}

TEST(CitationScanner, OutsideTheRepositoryAndSheetsAreFindings) {
    const std::string shared = std::string("..") + "/shared/notes";
    EXPECT_EQ(scan_text("// " + shared + "\n", k_probe, {}).size(), 1u);
    EXPECT_EQ(scan_text(std::string("// sh") + "eet 6: radiosity\n", k_probe, {}).size(), 1u);
    EXPECT_TRUE(scan_text("// a two-sided sheet of triangles\n", k_probe, {}).empty());
}

TEST(CitationScanner, UrlsAreNotRepositoryPaths) {
    EXPECT_TRUE(
        scan_text("// https://example.org/docs/" + md("GUIDE") + "\n", k_probe, {}).empty());
}

TEST(CitationScanner, StiffIdWithoutARowIsAFinding) {
    const std::set<std::string> ids = {"RZ-1"};
    EXPECT_TRUE(scan_text("// RZ-1 clip first\n", k_probe, ids).empty());
    const auto f = scan_text("// RZ-" + std::to_string(99) + " is not a case\n", k_probe, ids);
    ASSERT_EQ(f.size(), 1u) << describe(f);
}

TEST(RepositoryDocs, StiffCasesListEveryFamily) {
    const std::set<std::string> ids = repo_stiff_rows();
    for (const char* first : {"RZ-1", "RT-1", "RAD-1", "SM-1", "SV-1"})
        EXPECT_TRUE(ids.count(first)) << first;
}

TEST(RepositoryDocs, EveryCitationResolvesInsideTheRepository) {
    const std::set<std::string> ids = repo_stiff_rows();
    std::vector<Finding> all;
    for (const fs::path& p : text_files()) {
        const auto f = scan_text(slurp(p), p, ids);
        all.insert(all.end(), f.begin(), f.end());
    }
    EXPECT_TRUE(all.empty()) << describe(all);
}

TEST(RepositoryDocs, TestsNamedInStiffCasesExist) {
    static const std::regex test_decl(R"(\bTEST(?:_F|_P)?\((\w+),\s*(\w+)\))");
    static const std::regex cited(R"(\b([A-Z]\w*)\.([A-Z]\w*)\b)");
    std::set<std::string> tests;
    for (const fs::path& p : text_files()) {
        if (p.extension() != ".cpp") continue;
        std::istringstream in(slurp(p));
        for (std::string line; std::getline(in, line);) {
            std::smatch m;
            if (line.rfind("TEST", 0) == 0 && std::regex_search(line, m, test_decl))
                tests.insert(m[1].str() + "." + m[2].str());
        }
    }
    const std::string stiff = slurp(k_root / "scenes/stress/STIFF-CASES.md");
    for (std::sregex_iterator it(stiff.begin(), stiff.end(), cited), end; it != end; ++it)
        EXPECT_TRUE(tests.count(it->str()))
            << it->str() << " is named in scenes/stress/STIFF-CASES.md but is no test";
}
