// gtest assertions on absl::Status and absl::StatusOr, printing the status
// on failure.
#ifndef ISODEX_TESTS_UTIL_STATUS_MATCHERS_H_
#define ISODEX_TESTS_UTIL_STATUS_MATCHERS_H_

#include <gtest/gtest.h>

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/status_macros.h"

namespace isodex::testing {

inline absl::Status StatusOf(const absl::Status& s) { return s; }
template <typename T>
absl::Status StatusOf(const absl::StatusOr<T>& s) {
  return s.status();
}

}  // namespace isodex::testing

#define ASSERT_OK(expr)                                               \
  do {                                                                \
    const absl::Status _isodex_s = ::isodex::testing::StatusOf(expr); \
    ASSERT_TRUE(_isodex_s.ok()) << _isodex_s;                         \
  } while (false)
#define EXPECT_OK(expr)                                               \
  do {                                                                \
    const absl::Status _isodex_s = ::isodex::testing::StatusOf(expr); \
    EXPECT_TRUE(_isodex_s.ok()) << _isodex_s;                         \
  } while (false)

// ASSERT_OK_AND_ASSIGN(const Foo foo, MakeFoo()); in a function returning
// void: fails the test (printing the status) when MakeFoo() is an error.
#define ISODEX_ASSERT_OK_AND_ASSIGN_IMPL(var, lhs, expr) \
  auto var = (expr);                                     \
  ASSERT_TRUE(var.ok()) << var.status();                 \
  lhs = *std::move(var)
#define ASSERT_OK_AND_ASSIGN(lhs, expr) \
  ISODEX_ASSERT_OK_AND_ASSIGN_IMPL(ISODEX_STATUS_CONCAT(_isodex_statusor_, __LINE__), lhs, expr)

#endif  // ISODEX_TESTS_UTIL_STATUS_MATCHERS_H_
