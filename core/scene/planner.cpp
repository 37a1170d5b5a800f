#include "core/scene/planner.h"
#include "core/base/overloaded.h"

#include <fmt/format.h>

#include <algorithm>

namespace cl {

namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
}

/// Location of the i-th name of a [check] list, or the [check] table when not recorded.
SourceLoc name_loc(const std::vector<SourceLoc>& locs, size_t i, const SourceLoc& fallback) {
    return i < locs.size() ? locs[i] : fallback;
}

// Oracles whose comparison with our methods carries meaning only for certain methods are
// still paired with every running method: an image is an image. The oracle's own
// unsupported() decides what it can express.

/// One [[check.study]] entry, "knob=value" or (a sweep) "knob=v1,v2,...": the knob is the
/// method's and each value parses under its declaration (bad_input at the entry's string).
Status check_study_entry(const Method& m, const SettingValue& kv, bool sweep) {
    const size_t eq = kv.text.find('=');
    const std::string knob = kv.text.substr(0, eq);
    const std::string rest = eq == std::string::npos ? "" : kv.text.substr(eq + 1);
    std::vector<std::string> values;
    for (size_t b = 0; b <= rest.size();) {
        const size_t e = sweep ? std::min(rest.find(',', b), rest.size()) : rest.size();
        if (e > b || !sweep) values.push_back(rest.substr(b, e - b));
        b = e + 1;
    }
    for (const std::string& v : values) {
        Options o;
        o.values.emplace(knob, SettingValue{v, kv.loc});
        if (Status s = check_knobs(m, o); !s) return s;
    }
    return Ok{};
}

const Method* find_method(const std::vector<const Method*>& methods, const std::string& n) {
    const Method* found = nullptr;
    for (const Method* c : methods)
        if (c->name() == n) found = c;
    return found;
}

const OracleCandidate* find_oracle(const std::vector<OracleCandidate>& oracles,
                                   const std::string& n) {
    const OracleCandidate* found = nullptr;
    for (const auto& c : oracles)
        if (c.name == n) found = &c;
    return found;
}

std::vector<std::string> method_names(const std::vector<const Method*>& methods) {
    std::vector<std::string> names;
    for (const Method* m : methods)
        names.push_back(m->name());
    return names;
}

std::vector<std::string> oracle_names(const std::vector<OracleCandidate>& oracles) {
    std::vector<std::string> names;
    for (const auto& o : oracles)
        names.push_back(o.name);
    return names;
}

/// The first name of `listed` that is not one of `known`, as "WHAT: unknown KIND 'n' (KINDs:
/// ...)" at its place (`locs`, else `fallback`); `what` names the check, empty for [check].
Status check_known_names(const std::vector<std::string>& listed, const std::vector<SourceLoc>& locs,
                         const SourceLoc& fallback, const std::vector<std::string>& known,
                         std::string_view kind, const std::string& what = {}) {
    for (size_t i = 0; i < listed.size(); ++i) {
        const std::string& n = listed[i];
        if (std::find(known.begin(), known.end(), n) == known.end())
            return make_error(name_loc(locs, i, fallback),
                              fmt::format("{}unknown {} '{}' ({}s: {})",
                                          what.empty() ? "" : what + ": ", kind, n, kind,
                                          fmt::join(known, ", ")));
    }
    return Ok{};
}

/// Names the scene's [check] lists ask for must exist: a typo would silently drop a check
/// otherwise.
Status check_listed_names(const Check& check, const std::vector<const Method*>& methods,
                          const std::vector<OracleCandidate>& oracles) {
    if (Status s = check_known_names(check.methods.value_or(std::vector<std::string>{}),
                                     check.method_locs, check.loc, method_names(methods), "method");
        !s)
        return s;
    return check_known_names(check.oracles.value_or(std::vector<std::string>{}), check.oracle_locs,
                             check.loc, oracle_names(oracles), "oracle");
}

/// [check.settings.NAME]: the method or the oracle NAME validates its own keys.
Status check_settings_tables(const Scene& scene, const std::vector<const Method*>& methods,
                             const std::vector<OracleCandidate>& oracles) {
    const Check& check = scene.check;
    for (const auto& [owner, knobs] : check.settings) {
        const Method* m = find_method(methods, owner);
        const OracleCandidate* oc = find_oracle(oracles, owner);
        SourceLoc loc = knobs.empty() ? check.loc : knobs.begin()->second.loc;
        if (m) {
            Options o;
            o.values = knobs;
            // With the image: a per-pixel sample count over the work limit stops the plan.
            if (Status s = check_knobs(*m, o, &scene.image); !s) return s;
        } else if (oc) {
            if (oc->check_settings) {
                if (Status s = oc->check_settings(knobs); !s) return s;
            } else if (!knobs.empty()) {
                return make_error(loc,
                                  fmt::format("[check.settings.{}]: unknown setting '{}' (oracle "
                                              "'{}' takes no settings)",
                                              owner, knobs.begin()->first, owner));
            }
        } else {
            std::vector<std::string> names = method_names(methods);
            for (const auto& c : oracles)
                names.push_back(c.name);
            return make_error(loc,
                              fmt::format("[check.settings.{}]: neither a method nor an oracle "
                                          "(known: {})",
                                          owner, fmt::join(names, ", ")));
        }
    }
    return Ok{};
}

/// An oracle study's settings, checked by the oracle value by value as if the scene had set
/// them (an oracle without settings takes none to sweep or set).
Status check_oracle_study(const StudySpec& st, const std::vector<OracleCandidate>& oracles) {
    const OracleCandidate* oc = find_oracle(oracles, st.method);
    if (!oc)
        return make_error(st.method_loc,
                          fmt::format("[[check.study]]: unknown oracle '{}' (oracles: {})",
                                      st.method, fmt::join(oracle_names(oracles), ", ")));
    if (!oc->check_settings) {
        const auto& lists = {&st.sweeps, &st.sets, &st.truth_sets};
        for (const auto* list : lists)
            if (!list->empty())
                return make_error(
                    list->front().loc,
                    fmt::format("[[check.study]]: unknown setting '{}' (oracle '{}' takes no "
                                "settings, so none can be swept or set)",
                                list->front().text.substr(0, list->front().text.find('=')),
                                st.method));
    }
    // Every value the study will use, checked by the oracle as if the scene had set it.
    for (const auto* list : {&st.sweeps, &st.sets, &st.truth_sets})
        for (const SettingValue& kv : *list) {
            const size_t eq = kv.text.find('=');
            const std::string key = kv.text.substr(0, eq);
            const std::string values = eq == std::string::npos ? "" : kv.text.substr(eq + 1);
            for (size_t b = 0; b <= values.size();) {
                const size_t e = std::min(values.find(',', b), values.size());
                std::map<std::string, SettingValue> one;
                one.emplace(key, SettingValue{values.substr(b, e - b), kv.loc});
                if (Status s = oc->check_settings(one); !s) return s;
                b = e + 1;
            }
        }
    return Ok{};
}

/// [[check.study]]: the method must exist, every knob named must be one of its knobs and
/// every value (each of a sweep's "knob=v1,v2,...") must parse under the knob's declaration.
/// An oracle study's settings are checked by the oracle (check_oracle_study).
Status check_studies(const Check& check, const std::vector<const Method*>& methods,
                     const std::vector<OracleCandidate>& oracles) {
    for (const StudySpec& st : check.studies) {
        if (st.is_oracle) {
            if (Status s = check_oracle_study(st, oracles); !s) return s;
            continue;
        }
        const Method* m = find_method(methods, st.method);
        if (!m)
            return make_error(st.method_loc,
                              fmt::format("[[check.study]]: unknown method '{}' (methods: {})",
                                          st.method, fmt::join(method_names(methods), ", ")));
        for (const auto* list : {&st.sweeps, &st.sets, &st.truth_sets})
            for (const SettingValue& kv : *list)
                if (Status s = check_study_entry(*m, kv, list == &st.sweeps); !s) return s;
    }
    return Ok{};
}

/// The methods and oracles a check lists exist: `what` names the check in the message ("[[check.
/// metamorphic]] light-power"). Without methods to check against (a bare planner) any passes.
Status check_listed_subjects(const SourceLoc& loc, const std::string& what,
                             const std::optional<std::vector<std::string>>& listed_methods,
                             const std::vector<std::string>& listed_oracles,
                             const std::vector<const Method*>& methods,
                             const std::vector<OracleCandidate>& oracles) {
    if (!methods.empty())
        if (Status s = check_known_names(listed_methods.value_or(std::vector<std::string>{}), {},
                                         loc, method_names(methods), "method", what);
            !s)
            return s;
    return check_known_names(listed_oracles, {}, loc, oracle_names(oracles), "oracle", what);
}

/// [[check.metamorphic]] names real methods and oracles.
Status check_metamorphic(const Check& check, const std::vector<const Method*>& methods,
                         const std::vector<OracleCandidate>& oracles) {
    for (const MetamorphicSpec& mm : check.metamorphic)
        if (Status s = check_listed_subjects(mm.loc, "[[check.metamorphic]] " + mm.relation,
                                             mm.methods, mm.oracles, methods, oracles);
            !s)
            return s;
    return Ok{};
}

/// [[check.breakpoint]] names real methods and oracles; expect_break names one it sweeps.
Status check_breakpoints(const Check& check, const std::vector<const Method*>& methods,
                         const std::vector<OracleCandidate>& oracles) {
    for (const BreakpointSpec& bp : check.breakpoints) {
        if (Status s = check_listed_subjects(bp.loc, "[[check.breakpoint]] " + bp.name, bp.methods,
                                             bp.oracles, methods, oracles);
            !s)
            return s;
        for (const ExpectedBreak& e : bp.expect_break) {
            const bool swept = contains(bp.oracles, e.subject) ||
                               (bp.methods ? contains(*bp.methods, e.subject)
                                           : find_method(methods, e.subject) || methods.empty());
            if (!swept)
                return make_error(
                    e.loc, fmt::format("expect_break names '{}', which this sweep does not render "
                                       "(its methods and oracles)",
                                       e.subject));
        }
    }
    return Ok{};
}

/// Tolerance keys name real things: a typo would silently drop the bound otherwise.
Status check_tolerance_keys(const Check& check, const std::vector<const Method*>& methods,
                            const std::vector<OracleCandidate>& oracles) {
    const auto known = [&](const std::string& n) {
        return find_method(methods, n) || find_oracle(oracles, n);
    };
    for (const auto& [pair, tol] : check.tolerances) {
        const size_t colon = pair.find(':');
        const std::string a = pair.substr(0, colon), b = pair.substr(colon + 1);
        const SourceLoc at = tol.key_loc.known() ? tol.key_loc : tol.loc;
        if (!known(a))
            return make_error(
                at, fmt::format("[check.tolerance] \"{}\": '{}' is neither a method nor an oracle",
                                pair, a));
        if (b != "golden" && !known(b))
            return make_error(
                at, fmt::format("[check.tolerance] \"{}\": '{}' is neither a method, an oracle nor "
                                "\"golden\"",
                                pair, b));
        if (a == b)
            return make_error(
                at, fmt::format("[check.tolerance] \"{}\": a renderer against itself", pair));
    }
    return Ok{};
}

/// Which methods and oracles run, each left out with its reasons.
void plan_renderers(Plan& plan, const Scene& scene, const std::vector<const Method*>& methods,
                    const std::vector<OracleCandidate>& oracles) {
    const Check& check = scene.check;
    for (const Method* m : methods) {
        PlannedMethod pm;
        pm.name = m->name();
        if (check.methods && !contains(*check.methods, pm.name)) {
            pm.reasons.push_back("not listed in the scene's [check].methods");
        } else {
            pm.reasons = m->unsupported(scene);
        }
        pm.runs = pm.reasons.empty();
        if (pm.runs) pm.passes = m->passes(scene);
        plan.methods.push_back(std::move(pm));
    }
    for (const auto& o : oracles) {
        PlannedOracle po;
        po.name = o.name;
        if (check.oracles && !contains(*check.oracles, po.name))
            po.reasons.push_back("not listed in the scene's [check].oracles");
        else
            po.reasons = o.unsupported;
        po.runs = po.reasons.empty();
        plan.oracles.push_back(std::move(po));
    }
}

/// Every running method against every running oracle that serves it, against the methods its
/// tolerances name ("cross"), and against its golden image.
void plan_comparisons(Plan& plan, const Check& check, const std::vector<const Method*>& methods,
                      const std::vector<OracleCandidate>& oracles) {
    const auto runs = [](const auto& list, const std::string& n) {
        return std::any_of(list.begin(), list.end(),
                           [&](const auto& x) { return x.name == n && x.runs; });
    };
    for (const auto& pm : plan.methods) {
        if (!pm.runs) continue;
        for (size_t i = 0; i < plan.oracles.size(); ++i) {
            const PlannedOracle& po = plan.oracles[i];
            const auto& only = oracles[i].reference_for;
            if (po.runs && (only.empty() || contains(only, pm.name)))
                plan.comparisons.push_back({pm.name, po.name, "oracle"});
        }
        for (const auto& [pair, tol] : check.tolerances) {
            const size_t colon = pair.find(':');
            const std::string a = pair.substr(0, colon), b = pair.substr(colon + 1);
            if (a == pm.name && find_method(methods, b) && runs(plan.methods, b))
                plan.comparisons.push_back({pm.name, b, "cross"});
        }
        plan.comparisons.push_back({pm.name, "golden", "regression"});
    }
}

/// Ground truth for error-vs-time: the scene's choice, else the first oracle that runs (the
/// table lists the most exact first: analytic before Monte Carlo references).
Status choose_truth(Plan& plan, const Check& check) {
    if (!check.truth) {
        for (const auto& po : plan.oracles)
            if (po.runs) {
                plan.truth = po.name;
                break;
            }
        return Ok{};
    }
    const bool runs =
        std::any_of(plan.oracles.begin(), plan.oracles.end(),
                    [&](const PlannedOracle& o) { return o.name == *check.truth && o.runs; });
    const bool is_method =
        std::any_of(plan.methods.begin(), plan.methods.end(),
                    [&](const PlannedMethod& m) { return m.name == *check.truth; });
    const bool is_oracle =
        std::any_of(plan.oracles.begin(), plan.oracles.end(),
                    [&](const PlannedOracle& o) { return o.name == *check.truth; });
    if (!is_method && !is_oracle)
        return make_error(
            check.truth_loc.known() ? check.truth_loc : check.loc,
            fmt::format("[check].truth '{}' is neither a method nor an oracle", *check.truth));
    plan.truth = runs || is_method ? *check.truth : "";
    return Ok{};
}

} // namespace

SceneFeatures scene_features(const Scene& scene) {
    SceneFeatures f;
    f.lights = int(scene.lights.size());
    for (const auto& l : scene.lights) {
        f.shadow_casting_lights += l.shadows ? 1 : 0;
        f.area_lights += std::holds_alternative<AreaLight>(l.shape) ? 1 : 0;
    }
    for (const auto& m : scene.materials) {
        f.textured_materials += m.texture ? 1 : 0;
        f.emissive_materials += max_component(m.emission) > 0.0 ? 1 : 0;
        std::visit(Overloaded{
                       [&](const Lambert&) {},
                       [&](const Mirror&) { f.mirror_or_glass_materials++; },
                       [&](const Glass&) { f.mirror_or_glass_materials++; },
                       [&](const auto&) { f.non_lambert_materials++; },
                   },
                   m.model);
    }
    for (const auto& o : scene.objects) {
        f.csg_objects += std::holds_alternative<Csg>(o.shape) ? 1 : 0;
        f.meshes += std::holds_alternative<Mesh>(o.shape) ? 1 : 0;
    }
    f.background_lights = max_component(scene.world.background) > 0.0;
    f.probes = int(scene.check.probes.size());
    return f;
}

Expected<Plan> make_plan(const Scene& scene, const std::vector<const Method*>& methods,
                         const std::vector<OracleCandidate>& oracles) {
    Plan plan;
    plan.scene = scene.name;
    plan.features = scene_features(scene);
    const Check& check = scene.check;
    if (Status s = check_listed_names(check, methods, oracles); !s) return s.error();
    if (Status s = check_settings_tables(scene, methods, oracles); !s) return s.error();
    if (Status s = check_studies(check, methods, oracles); !s) return s.error();
    if (Status s = check_metamorphic(check, methods, oracles); !s) return s.error();
    if (Status s = check_breakpoints(check, methods, oracles); !s) return s.error();
    plan_renderers(plan, scene, methods, oracles);
    if (Status s = check_tolerance_keys(check, methods, oracles); !s) return s.error();
    plan_comparisons(plan, check, methods, oracles);
    plan.probes = !check.probes.empty();
    if (Status s = choose_truth(plan, check); !s) return s.error();
    return plan;
}

std::string format_plan(const Plan& plan) {
    std::string out = fmt::format("plan for scene '{}'\n", plan.scene);
    const SceneFeatures& f = plan.features;
    out += fmt::format(
        "  content: {} light(s) ({} cast shadows, {} area), {} textured, {} mirror/glass, "
        "{} emissive, {} non-Lambert material(s), {} mesh(es), {} CSG, {} probe(s)\n",
        f.lights, f.shadow_casting_lights, f.area_lights, f.textured_materials,
        f.mirror_or_glass_materials, f.emissive_materials, f.non_lambert_materials, f.meshes,
        f.csg_objects, f.probes);
    out += "  methods:\n";
    for (const auto& m : plan.methods) {
        if (!m.runs) {
            out += fmt::format("    - {:<10} n.a.: {}\n", m.name, fmt::join(m.reasons, "; "));
            continue;
        }
        out += fmt::format("    + {}\n", m.name);
        for (const auto& p : m.passes)
            out += fmt::format("        {} {:<28} {}\n", p.needed ? "+" : "-", p.name, p.reason);
    }
    out += "  oracles:\n";
    for (const auto& o : plan.oracles) {
        if (o.runs)
            out += fmt::format("    + {}\n", o.name);
        else
            out += fmt::format("    - {:<10} n.a.: {}\n", o.name, fmt::join(o.reasons, "; "));
    }
    out += "  comparisons:\n";
    if (plan.comparisons.empty()) out += "    (none: no method runs)\n";
    for (const auto& c : plan.comparisons)
        out += fmt::format("    {} vs {} ({})\n", c.method, c.against, c.kind);
    if (plan.probes) out += "    probes: checked on every method that runs\n";
    out +=
        fmt::format("  truth for error-vs-time: {}\n", plan.truth.empty() ? "(none)" : plan.truth);
    return out;
}

} // namespace cl
