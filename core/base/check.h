#pragma once
/// CHECKs guard invariants that only a bug can break. On failure they print both operands and
/// the location and abort; they are on in every build type, because a renderer under test that
/// silently continues past a broken invariant produces a verdict nobody can trust.

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace cl::detail {
[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
    std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", file, line, what.c_str());
    std::abort();
}
template <class A, class B> std::string check_operands(const char* expr, const A& a, const B& b) {
    std::ostringstream s;
    s << expr << " (" << a << " vs " << b << ")";
    return s.str();
}
} // namespace cl::detail

#define CL_CHECK(cond)                                                                             \
    do {                                                                                           \
        if (!(cond)) ::cl::detail::check_failed(__FILE__, __LINE__, #cond);                        \
    } while (0)

#define CL_CHECK_OP(a, op, b)                                                                      \
    do {                                                                                           \
        const auto& cl_a_ = (a);                                                                   \
        const auto& cl_b_ = (b);                                                                   \
        if (!(cl_a_ op cl_b_))                                                                     \
            ::cl::detail::check_failed(                                                            \
                __FILE__, __LINE__,                                                                \
                ::cl::detail::check_operands(#a " " #op " " #b, cl_a_, cl_b_));                    \
    } while (0)

#define CL_CHECK_EQ(a, b) CL_CHECK_OP(a, ==, b)
#define CL_CHECK_NE(a, b) CL_CHECK_OP(a, !=, b)
#define CL_CHECK_LT(a, b) CL_CHECK_OP(a, <, b)
#define CL_CHECK_LE(a, b) CL_CHECK_OP(a, <=, b)
#define CL_CHECK_GT(a, b) CL_CHECK_OP(a, >, b)
#define CL_CHECK_GE(a, b) CL_CHECK_OP(a, >=, b)
