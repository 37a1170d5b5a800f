#include "reports/suite/junit.h"

#include <fmt/format.h>

namespace cl {

std::string xml_escape(const std::string& s) {
    std::string o;
    o.reserve(s.size());
    for (unsigned char c : s) {
        switch (c) {
        case '&':
            o += "&amp;";
            break;
        case '<':
            o += "&lt;";
            break;
        case '>':
            o += "&gt;";
            break;
        case '"':
            o += "&quot;";
            break;
        case '\'':
            o += "&apos;";
            break;
        default:
            // XML 1.0 forbids most control characters even as references.
            if (c < 0x20 && c != '\n' && c != '\t' && c != '\r')
                o += '?';
            else
                o += char(c);
        }
    }
    return o;
}

std::string render_junit(const RunRecord& run) {
    const auto t = run.totals();
    std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    x += fmt::format("<testsuites name=\"crosslight\" tests=\"{}\" failures=\"{}\" errors=\"{}\" "
                     "skipped=\"{}\" time=\"{:.3f}\" timestamp=\"{}\">\n",
                     t.at("pass") + t.at("warn") + t.at("fail") + t.at("n.a.") + t.at("error"),
                     t.at("fail"), t.at("error"), t.at("n.a."), run.wall_seconds,
                     xml_escape(run.started));
    for (const auto& s : run.scenes) {
        int fails = 0, errors = 0, skipped = 0;
        for (const auto& c : s.comparisons) {
            fails += c.verdict == Verdict::fail;
            errors += c.verdict == Verdict::error;
            skipped += c.verdict == Verdict::na;
        }
        for (const auto& p : s.probes)
            fails += !p.pass;
        x += fmt::format(
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\">\n",
            xml_escape(s.name), s.comparisons.size() + s.probes.size(), fails, errors, skipped);
        const std::string cls = xml_escape(fmt::format("crosslight.{}.{}", s.topic, s.name));
        for (const auto& c : s.comparisons) {
            x += fmt::format(
                "    <testcase classname=\"{}\" name=\"{} vs {} ({})\" time=\"{:.3f}\">\n", cls,
                xml_escape(c.method), xml_escape(c.against), xml_escape(c.kind), c.wall_seconds);
            const std::string msg = xml_escape(c.reason);
            const std::string detail = xml_escape(
                fmt::format("{}\ntolerance: {} {} {} ({})\nreproduce: {}", c.reason, c.metric,
                            c.limit_is_min ? ">=" : "<=", c.limit, c.why, c.command));
            switch (c.verdict) {
            case Verdict::fail:
                x += fmt::format("      <failure message=\"{}\">{}</failure>\n", msg, detail);
                break;
            case Verdict::error:
                x += fmt::format("      <error message=\"{}\">{}</error>\n", msg, detail);
                break;
            case Verdict::na:
                x += fmt::format("      <skipped message=\"{}\"/>\n", msg);
                break;
            case Verdict::warn:
                x += fmt::format("      <system-out>warn: {}</system-out>\n", detail);
                break;
            case Verdict::pass:
                break;
            }
            x += "    </testcase>\n";
        }
        for (const auto& p : s.probes) {
            x += fmt::format("    <testcase classname=\"{}\" name=\"{} probe ({}, {})\">\n", cls,
                             xml_escape(p.method), p.x, p.y);
            if (!p.pass)
                x += fmt::format("      <failure message=\"{}\"/>\n",
                                 xml_escape(fmt::format(
                                     "got ({:.7g}, {:.7g}, {:.7g}), expected ({:.7g}, {:.7g}, "
                                     "{:.7g}) within rel {} abs {}: {}",
                                     p.got[0], p.got[1], p.got[2], p.expected[0], p.expected[1],
                                     p.expected[2], p.rel_tol, p.abs_tol, p.why)));
            x += "    </testcase>\n";
        }
        x += "  </testsuite>\n";
    }
    x += "</testsuites>\n";
    return x;
}

} // namespace cl
