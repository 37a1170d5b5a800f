#pragma once
/// The visitor of std::visit over a variant, built from one lambda per alternative.

namespace cl {

/// std::visit(Overloaded{[](const A&) {...}, [](const B&) {...}}, v).
template <class... Ts> struct Overloaded : Ts... { using Ts::operator()...; };
// clang before 17 has no deduction for aggregates (P1816); the fuzz preset builds with clang 14.
template <class... Ts> Overloaded(Ts...) -> Overloaded<Ts...>;

} // namespace cl
