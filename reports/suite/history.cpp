#include "reports/suite/history.h"

#include <fmt/format.h>
#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

namespace cl {

namespace {

constexpr const char* k_schema = R"sql(
CREATE TABLE IF NOT EXISTS runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  started TEXT NOT NULL, finished TEXT, wall_seconds REAL,
  command TEXT, quality TEXT, host TEXT, version TEXT,
  pass INTEGER, warn INTEGER, fail INTEGER, na INTEGER, error INTEGER, exit_code INTEGER);
CREATE TABLE IF NOT EXISTS results (
  run_id INTEGER NOT NULL REFERENCES runs(id),
  scene TEXT NOT NULL, method TEXT NOT NULL, against TEXT NOT NULL, kind TEXT NOT NULL,
  verdict TEXT NOT NULL, metric TEXT, value REAL, limit_value REAL, reason TEXT,
  wall_seconds REAL);
CREATE INDEX IF NOT EXISTS results_by_cell ON results(scene, method, against);
)sql";

struct DbCloser {
    void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct StmtCloser {
    void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, DbCloser>;
using Stmt = std::unique_ptr<sqlite3_stmt, StmtCloser>;

Diagnostic db_error(const std::filesystem::path& path, sqlite3* db, const char* what) {
    return io_error(path.string(),
                    fmt::format("history: {}: {}", what, db ? sqlite3_errmsg(db) : "?"));
}

Expected<Db> open_db(const std::filesystem::path& path, int flags) {
    sqlite3* raw = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &raw, flags, nullptr);
    Db db(raw);
    if (rc != SQLITE_OK) return db_error(path, raw, "cannot open");
    // Parallel validate runs (a batch scheduler) may append at the same time: wait, don't fail.
    sqlite3_busy_timeout(raw, 10000);
    return db;
}

/// The columns of our tables, as k_schema makes them: a database without them is not ours.
const std::map<std::string, std::vector<std::string>>& schema_columns() {
    static const std::map<std::string, std::vector<std::string>> columns{
        {"runs",
         {"id", "started", "finished", "wall_seconds", "command", "quality", "host", "version",
          "pass", "warn", "fail", "na", "error", "exit_code"}},
        {"results",
         {"run_id", "scene", "method", "against", "kind", "verdict", "metric", "value",
          "limit_value", "reason", "wall_seconds"}}};
    return columns;
}

/// The first column of every row of `sql`.
Expected<std::vector<std::string>> query_strings(const std::filesystem::path& path, sqlite3* h,
                                                 const std::string& sql) {
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(h, sql.c_str(), -1, &raw, nullptr) != SQLITE_OK)
        return db_error(path, h, "cannot read");
    Stmt s(raw);
    std::vector<std::string> rows;
    int rc;
    while ((rc = sqlite3_step(raw)) == SQLITE_ROW) {
        const unsigned char* t = sqlite3_column_text(raw, 0);
        rows.emplace_back(t ? reinterpret_cast<const char*>(t) : "");
    }
    if (rc != SQLITE_DONE) return db_error(path, h, "cannot read");
    return rows;
}

/// Our tables with our columns, or no table at all (a new or empty database).
Status check_schema(const std::filesystem::path& path, sqlite3* h) {
    auto tables = query_strings(path, h, "SELECT name FROM sqlite_master WHERE type = 'table'");
    if (!tables) return tables.error();
    const std::set<std::string> have(tables->begin(), tables->end());
    if (have.empty() || (have.size() == 1 && have.count("sqlite_sequence"))) return Ok{};
    for (const auto& [table, columns] : schema_columns()) {
        if (!have.count(table))
            return io_error(
                path.string(),
                fmt::format("history: not a crosslight history (it has no '{}' table)", table));
        auto cols =
            query_strings(path, h, fmt::format("SELECT name FROM pragma_table_info('{}')", table));
        if (!cols) return cols.error();
        for (const auto& c : columns)
            if (std::find(cols->begin(), cols->end(), c) == cols->end())
                return io_error(
                    path.string(),
                    fmt::format("history: not a crosslight history (table '{}' has no column '{}')",
                                table, c));
    }
    return Ok{};
}

/// The kind of a results row that holds the first try of a re-run cell.
constexpr const char* k_first_try_kind = "first-try";

void bind_double(sqlite3_stmt* s, int i, double v) {
    if (std::isfinite(v))
        sqlite3_bind_double(s, i, v);
    else
        sqlite3_bind_null(s, i); // SQLite REAL has no NaN; NULL keeps "no number" visible.
}

} // namespace

Status check_history(const std::filesystem::path& path) {
    std::error_code ec;
    const std::filesystem::path parent =
        path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
    if (std::filesystem::is_directory(path, ec))
        return io_error(path.string(), "history: is a folder, not a database file");
    if (!std::filesystem::is_directory(parent, ec))
        return io_error(path.string(),
                        fmt::format("history: its folder '{}' does not exist", parent.string()));
    // SQLite writes its journal beside the database: the folder must be writable either way.
    if (::access(parent.c_str(), W_OK) != 0)
        return io_error(path.string(), fmt::format("history: its folder is not writable: {}",
                                                   std::strerror(errno)));
    if (!std::filesystem::exists(path, ec)) return Ok{};
    auto db = open_db(path, SQLITE_OPEN_READWRITE);
    if (!db) return db.error();
    sqlite3* h = db->get();
    if (sqlite3_db_readonly(h, "main") == 1)
        return io_error(path.string(), "history: the file is read-only");
    // quick_check reads every page: a truncated or damaged file fails now, not after rendering.
    auto check = query_strings(path, h, "PRAGMA quick_check");
    if (!check) return check.error();
    if (check->empty() || check->front() != "ok")
        return io_error(path.string(), "history: the database is damaged: " +
                                           (check->empty() ? std::string("?") : check->front()));
    return check_schema(path, h);
}

namespace {

Expected<int64_t> insert_run(const std::filesystem::path& path, sqlite3* h, const RunRecord& run);

} // namespace

Expected<int64_t> append_history(const std::filesystem::path& path, const RunRecord& run) {
    std::error_code ec;
    const bool existed = std::filesystem::exists(path, ec);
    Expected<int64_t> id = [&]() -> Expected<int64_t> {
        auto db = open_db(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
        if (!db) return db.error();
        return insert_run(path, db->get(), run);
    }();
    if (!id && !existed) { // leave no empty database behind
        std::filesystem::remove(path, ec);
        std::filesystem::remove(path.string() + "-journal", ec);
    }
    return id;
}

Status remove_history_run(const std::filesystem::path& path, int64_t id) {
    auto db = open_db(path, SQLITE_OPEN_READWRITE);
    if (!db) return db.error();
    sqlite3* h = db->get();
    const std::string sql = fmt::format("BEGIN IMMEDIATE; DELETE FROM results WHERE run_id = {0}; "
                                        "DELETE FROM runs WHERE id = {0}; COMMIT;",
                                        id);
    if (sqlite3_exec(h, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
        Diagnostic d = db_error(path, h, "cannot remove the run");
        sqlite3_exec(h, "ROLLBACK", nullptr, nullptr, nullptr);
        return d;
    }
    return Ok{};
}

namespace {

/// Inserts the run's row (its totals and exit code); false when SQLite refused.
bool insert_run_row(sqlite3* h, const RunRecord& run) {
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(h,
                           "INSERT INTO runs(started, finished, wall_seconds, command, quality, "
                           "host, version, pass, warn, fail, na, error, exit_code) "
                           "VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?)",
                           -1, &raw, nullptr) != SQLITE_OK)
        return false;
    Stmt s(raw);
    sqlite3_bind_text(raw, 1, run.started.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(raw, 2, run.finished.c_str(), -1, SQLITE_TRANSIENT);
    bind_double(raw, 3, run.wall_seconds);
    sqlite3_bind_text(raw, 4, run.command.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(raw, 5, run.quality.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(raw, 6, run.host.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(raw, 7, run.version.c_str(), -1, SQLITE_TRANSIENT);
    const auto t = run.totals();
    int col = 8;
    for (const char* k : {"pass", "warn", "fail", "n.a.", "error"})
        sqlite3_bind_int(raw, col++, t.at(k));
    sqlite3_bind_int(raw, 13, run.exit_code());
    return sqlite3_step(raw) == SQLITE_DONE;
}

/// One row of the results table, as insert_results writes it.
struct ResultRow {
    const std::string &scene, &method, &against, &kind;
    std::string verdict;
    const std::string& metric;
    double value, limit;
    const std::string& reason;
    double wall;
};

/// The prepared INSERT of the results rows of one run.
class ResultInsert {
  public:
    ResultInsert(sqlite3* h, sqlite3_int64 run_id) : m_run_id(run_id) {
        sqlite3_stmt* raw = nullptr;
        if (sqlite3_prepare_v2(
                h,
                "INSERT INTO results(run_id, scene, method, against, kind, verdict, metric, "
                "value, limit_value, reason, wall_seconds) VALUES(?,?,?,?,?,?,?,?,?,?,?)",
                -1, &raw, nullptr) == SQLITE_OK)
            m_stmt.reset(raw);
    }
    bool prepared() const { return m_stmt != nullptr; }
    bool insert(const ResultRow& r) {
        sqlite3_stmt* raw = m_stmt.get();
        sqlite3_reset(raw);
        sqlite3_bind_int64(raw, 1, m_run_id);
        int col = 2;
        for (const std::string* text :
             {&r.scene, &r.method, &r.against, &r.kind, &r.verdict, &r.metric})
            sqlite3_bind_text(raw, col++, text->c_str(), -1, SQLITE_TRANSIENT);
        bind_double(raw, 8, r.value);
        bind_double(raw, 9, r.limit);
        sqlite3_bind_text(raw, 10, r.reason.c_str(), -1, SQLITE_TRANSIENT);
        bind_double(raw, 11, r.wall);
        return sqlite3_step(raw) == SQLITE_DONE;
    }

  private:
    sqlite3_int64 m_run_id;
    Stmt m_stmt;
};

/// Inserts every comparison (and the first try of a re-run cell) and probe of the run: what
/// failed, for the rollback's message, or null.
const char* insert_results(sqlite3* h, sqlite3_int64 run_id, const RunRecord& run) {
    ResultInsert rows(h, run_id);
    if (!rows.prepared()) return "cannot prepare";
    for (const auto& sc : run.scenes) {
        for (const auto& c : sc.comparisons) {
            if (!rows.insert({sc.name, c.method, c.against, c.kind, verdict_name(c.verdict),
                              c.metric, c.value, c.limit, c.reason, c.wall_seconds}))
                return "cannot insert a result";
            // The first try of a re-run cell, under its own kind so trends skip it.
            if (c.first_try &&
                !rows.insert(
                    {sc.name, c.method, c.against, k_first_try_kind,
                     verdict_name(c.first_try->verdict), c.metric, c.first_try->value, c.limit,
                     fmt::format("run seed {}: {}", c.first_try->seed, c.first_try->reason),
                     c.wall_seconds}))
                return "cannot insert a first try";
        }
        for (const auto& p : sc.probes)
            if (!rows.insert({sc.name, p.method, fmt::format("probe({},{})", p.x, p.y), "probe",
                              p.pass ? "pass" : "fail", "worst_rel", p.worst_rel, p.rel_tol, p.why,
                              0.0}))
                return "cannot insert a probe";
    }
    return nullptr;
}

Expected<int64_t> insert_run(const std::filesystem::path& path, sqlite3* h, const RunRecord& run) {
    if (sqlite3_exec(h, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK)
        return db_error(path, h, "cannot begin");
    auto rollback = [&](const char* what) {
        Diagnostic d = db_error(path, h, what);
        sqlite3_exec(h, "ROLLBACK", nullptr, nullptr, nullptr);
        return d;
    };
    // Inside the transaction: a run that cannot be recorded leaves no half-made schema either.
    if (sqlite3_exec(h, k_schema, nullptr, nullptr, nullptr) != SQLITE_OK)
        return rollback("cannot create the schema");
    if (!insert_run_row(h, run)) return rollback("cannot insert the run");
    const sqlite3_int64 run_id = sqlite3_last_insert_rowid(h);
    if (const char* failed = insert_results(h, run_id, run)) return rollback(failed);
    if (sqlite3_exec(h, "COMMIT", nullptr, nullptr, nullptr) != SQLITE_OK)
        return rollback("cannot commit");
    return int64_t{run_id};
}

} // namespace

Expected<int64_t> history_run_count(const std::filesystem::path& path) {
    if (!std::filesystem::exists(path)) return int64_t{0};
    auto db = open_db(path, SQLITE_OPEN_READONLY);
    if (!db) return db.error();
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(db->get(), "SELECT COUNT(*) FROM runs", -1, &raw, nullptr) != SQLITE_OK)
        return int64_t{0}; // no runs table yet
    Stmt s(raw);
    if (sqlite3_step(raw) != SQLITE_ROW) return db_error(path, db->get(), "cannot count runs");
    return int64_t{sqlite3_column_int64(raw, 0)};
}

const HistorySeries* HistoryTrends::find(const std::string& scene, const std::string& method,
                                         const std::string& against,
                                         const std::string& metric) const {
    for (const HistorySeries& s : series)
        if (s.scene == scene && s.method == method && s.against == against && s.metric == metric)
            return &s;
    return nullptr;
}

const HistorySeries* HistoryTrends::find_last(const std::string& scene, const std::string& method,
                                              const std::string& against) const {
    for (const HistorySeries& s : series)
        if (s.scene == scene && s.method == method && s.against == against && !runs.empty() &&
            s.runs.back() == runs.back())
            return &s;
    return nullptr;
}

namespace {

double column_double(sqlite3_stmt* s, int i) {
    return sqlite3_column_type(s, i) == SQLITE_NULL ? NAN : sqlite3_column_double(s, i);
}

std::string column_text(sqlite3_stmt* s, int i) {
    const unsigned char* t = sqlite3_column_text(s, i);
    return t ? reinterpret_cast<const char*>(t) : "";
}

/// The ids and start times of the last `last` runs, ascending.
Status read_runs(const std::filesystem::path& path, sqlite3* h, int last, HistoryRuns which,
                 HistoryTrends& t) {
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(h,
                           "SELECT id, started FROM runs WHERE ? OR quality IS NOT ? "
                           "ORDER BY id DESC LIMIT ?",
                           -1, &raw, nullptr) != SQLITE_OK)
        return db_error(path, h, "cannot read the runs");
    Stmt s(raw);
    sqlite3_bind_int(raw, 1, which == HistoryRuns::all);
    sqlite3_bind_text(raw, 2, k_bench_quality, -1, SQLITE_STATIC);
    sqlite3_bind_int(raw, 3, last);
    int rc;
    while ((rc = sqlite3_step(raw)) == SQLITE_ROW) {
        t.runs.insert(t.runs.begin(), sqlite3_column_int64(raw, 0));
        t.started.insert(t.started.begin(), column_text(raw, 1));
    }
    if (rc != SQLITE_DONE) return db_error(path, h, "cannot read the runs");
    return Ok{};
}

/// Every comparison row of the window's runs, grouped into series (ordered by the cell).
Status read_series(const std::filesystem::path& path, sqlite3* h, HistoryTrends& t) {
    if (t.runs.empty()) return Ok{};
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(h,
                           "SELECT run_id, scene, method, against, kind, verdict, metric, value, "
                           "limit_value FROM results WHERE run_id IN (SELECT value FROM "
                           "json_each(?)) AND kind NOT IN ('probe', ?) "
                           "ORDER BY scene, method, against, metric, run_id",
                           -1, &raw, nullptr) != SQLITE_OK)
        return db_error(path, h, "cannot read the results");
    Stmt s(raw);
    std::string ids = "[";
    for (int64_t id : t.runs)
        ids += fmt::format("{}{}", ids.size() > 1 ? "," : "", id);
    ids += "]";
    sqlite3_bind_text(raw, 1, ids.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(raw, 2, k_first_try_kind, -1, SQLITE_STATIC);
    int rc;
    while ((rc = sqlite3_step(raw)) == SQLITE_ROW) {
        const std::string scene = column_text(raw, 1), method = column_text(raw, 2),
                          against = column_text(raw, 3), metric = column_text(raw, 6);
        if (t.series.empty() || t.series.back().scene != scene ||
            t.series.back().method != method || t.series.back().against != against ||
            t.series.back().metric != metric)
            t.series.push_back(
                {scene, method, against, column_text(raw, 4), metric, {}, {}, {}, {}});
        HistorySeries& hs = t.series.back();
        hs.runs.push_back(sqlite3_column_int64(raw, 0));
        hs.verdicts.push_back(column_text(raw, 5));
        hs.values.push_back(column_double(raw, 7));
        hs.limits.push_back(column_double(raw, 8));
    }
    if (rc != SQLITE_DONE) return db_error(path, h, "cannot read the results");
    return Ok{};
}

bool failing(const std::string& verdict) {
    return verdict == "fail" || verdict == "error";
}

/// The band [lo, hi] the finite earlier values of a series span, and how many there were.
struct Band {
    double lo = INFINITY, hi = -INFINITY;
    int n = 0;
};

Band measured_band(const HistorySeries& s) {
    Band b;
    for (double v : s.values)
        if (std::isfinite(v)) {
            b.lo = std::min(b.lo, v);
            b.hi = std::max(b.hi, v);
            ++b.n;
        }
    return b;
}

} // namespace

Expected<HistoryTrends> read_history(const std::filesystem::path& path, int last,
                                     HistoryRuns which) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        return io_error(path.string(), std::filesystem::exists(path, ec)
                                           ? "history: not a regular file"
                                           : "history: no such file (nothing was created)");
    // Read-only: a read must never create, migrate or lock out a writer's file.
    auto db = open_db(path, SQLITE_OPEN_READONLY);
    if (!db) return db.error();
    if (Status s = check_schema(path, db->get()); !s) return s.error();
    HistoryTrends t;
    auto tables =
        query_strings(path, db->get(), "SELECT name FROM sqlite_master WHERE name = 'runs'");
    if (!tables) return tables.error();
    if (tables->empty()) return t; // a database with no run yet
    if (Status s = read_runs(path, db->get(), last, which, t); !s) return s.error();
    if (Status s = read_series(path, db->get(), t); !s) return s.error();
    return t;
}

std::string utc_now() {
    const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

Expected<RunRecord> bench_run(const std::filesystem::path& summary) {
    std::ifstream f(summary);
    if (!f) return io_error(summary.string(), std::string("cannot read: ") + std::strerror(errno));
    // ratio()'s line: label, wall ratio, cpu ratio (nan when not measured), the two cases.
    static const std::regex line(R"(^\s+(\S.*?)\s+wall\s+(\S+)\s+cpu\s+(\S+)\s+\((.+)\)\s*$)");
    RunRecord run;
    run.started = run.finished = utc_now();
    run.command = "crosslight history --record-bench " + summary.string();
    run.quality = k_bench_quality;
    SceneRecord sc;
    sc.name = "cl_bench";
    std::string text;
    for (int n = 1; std::getline(f, text); ++n) {
        std::smatch m;
        if (!std::regex_match(text, m, line)) continue;
        for (const auto& [metric, value] :
             {std::pair{"wall_ratio", m[2].str()}, std::pair{"cpu_ratio", m[3].str()}}) {
            ComparisonRecord c;
            c.method = m[1].str();
            c.against = m[4].str();
            c.kind = "bench";
            c.metric = metric;
            c.verdict = Verdict::na;
            c.reason = "recorded, not judged";
            char* end = nullptr;
            c.value = std::strtod(value.c_str(), &end); // "nan" reads as NaN: kept, as NULL
            if (end == value.c_str() || *end)
                return make_error(SourceLoc{summary.string(), n, 1},
                                  fmt::format("not a ratio: '{}'", value));
            sc.comparisons.push_back(c);
        }
    }
    if (sc.comparisons.empty())
        return make_error(
            SourceLoc{summary.string(), 0, 0},
            "no cl_bench ratio line in the file (\"  LABEL  wall W   cpu C   (A / B)\")");
    run.scenes.push_back(std::move(sc));
    return run;
}

const char* change_kind_name(HistoryChange::Kind k) {
    switch (k) {
    case HistoryChange::Kind::new_failure:
        return "new failure";
    case HistoryChange::Kind::fixed:
        return "fixed";
    case HistoryChange::Kind::drift:
        return "drift";
    }
    return "?";
}

namespace {

// Drift: a comparison that passes now and passed last run, whose value left the band
// [min - spread, max + spread] of its earlier runs in the window. The measured noise is that
// spread (max - min over at least k_min_noise_runs earlier runs): for a Monte Carlo cell it is
// what reseeding did to the metric; for a deterministic cell it is 0, so any move is a change
// of the code or the toolchain, which is what a nightly wants to see.
std::optional<HistoryChange> drift(const HistorySeries& s, const ComparisonRecord& c,
                                   HistoryChange ch) {
    // Three earlier values: fewer cannot tell a spread from one lucky pair.
    constexpr int k_min_noise_runs = 3;
    if (s.metric != c.metric || !std::isfinite(c.value)) return std::nullopt;
    const Band band = measured_band(s);
    const double spread = band.hi - band.lo;
    if (band.n < k_min_noise_runs || (c.value <= band.hi + spread && c.value >= band.lo - spread))
        return std::nullopt;
    ch.noise = spread;
    ch.noise_runs = band.n;
    return ch;
}

/// The change of one comparison from the newest run of its series, if any.
std::optional<HistoryChange> change_of(const HistorySeries& s, const std::string& scene,
                                       const ComparisonRecord& c) {
    const std::string was = s.verdicts.back(), is = verdict_name(c.verdict);
    HistoryChange ch{HistoryChange::Kind::drift,
                     scene,
                     c.method,
                     c.against,
                     c.metric,
                     was,
                     is,
                     s.values.back(),
                     c.value,
                     0.0,
                     0};
    if (failing(is) != failing(was)) {
        ch.kind = failing(is) ? HistoryChange::Kind::new_failure : HistoryChange::Kind::fixed;
        return ch;
    }
    if (was == "pass" && is == "pass") return drift(s, c, ch);
    return std::nullopt;
}

} // namespace

std::vector<HistoryChange> changes_since_last(const HistoryTrends& before, const RunRecord& now) {
    std::vector<HistoryChange> out;
    for (const auto& sc : now.scenes)
        for (const auto& c : sc.comparisons)
            if (const HistorySeries* s = before.find_last(sc.name, c.method, c.against))
                if (auto ch = change_of(*s, sc.name, c)) out.push_back(*ch);
    return out;
}

Expected<std::map<std::string, double>> scene_seconds(const std::filesystem::path& path,
                                                      const std::string& quality) {
    std::map<std::string, double> seconds;
    auto db = open_db(path, SQLITE_OPEN_READONLY); // a read: never creates or locks out a writer
    if (!db) return db.error();
    if (Status s = check_schema(path, db->get()); !s) return s.error();
    auto tables =
        query_strings(path, db->get(), "SELECT name FROM sqlite_master WHERE name = 'results'");
    if (!tables) return tables.error();
    if (tables->empty()) return seconds;
    // A method's render time is on each of its comparisons: the largest counts once a method.
    sqlite3_stmt* raw = nullptr;
    if (sqlite3_prepare_v2(db->get(),
                           "SELECT r.scene, MAX(r.wall_seconds) FROM results r WHERE r.kind IS NOT "
                           "? AND r.run_id = (SELECT MAX(x.run_id) FROM results x JOIN runs u ON "
                           "u.id = x.run_id WHERE x.scene = r.scene AND u.quality = ?) "
                           "GROUP BY r.scene, r.method",
                           -1, &raw, nullptr) != SQLITE_OK)
        return db_error(path, db->get(), "cannot read the run times");
    Stmt st(raw);
    sqlite3_bind_text(raw, 1, k_first_try_kind, -1, SQLITE_STATIC);
    sqlite3_bind_text(raw, 2, quality.c_str(), -1, SQLITE_TRANSIENT);
    int rc;
    while ((rc = sqlite3_step(raw)) == SQLITE_ROW)
        if (sqlite3_column_type(raw, 1) != SQLITE_NULL)
            seconds[column_text(raw, 0)] += sqlite3_column_double(raw, 1);
    if (rc != SQLITE_DONE) return db_error(path, db->get(), "cannot read the run times");
    return seconds;
}

} // namespace cl
