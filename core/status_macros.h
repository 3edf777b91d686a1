// Early-return helpers for absl::Status / StatusOr, shared by every library.
#ifndef ISODEX_CORE_STATUS_MACROS_H_
#define ISODEX_CORE_STATUS_MACROS_H_

#include <string_view>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace isodex {
// absl::string_view is not std::string_view in this abseil build: converts
// for absl::StrCat and friends.
inline absl::string_view Sv(std::string_view s) { return {s.data(), s.size()}; }
}  // namespace isodex

#define ISODEX_RETURN_IF_ERROR(expr)   \
  do {                                 \
    absl::Status _status = (expr);     \
    if (!_status.ok()) return _status; \
  } while (false)

#define ISODEX_ASSIGN_OR_RETURN_IMPL(var, lhs, expr) \
  auto var = (expr);                                 \
  if (!var.ok()) return var.status();                \
  lhs = std::move(*var)
#define ISODEX_STATUS_CONCAT_INNER(a, b) a##b
#define ISODEX_STATUS_CONCAT(a, b) ISODEX_STATUS_CONCAT_INNER(a, b)
// lhs may declare a variable: ISODEX_ASSIGN_OR_RETURN(Foo foo, MakeFoo());
#define ISODEX_ASSIGN_OR_RETURN(lhs, expr)                                 \
  ISODEX_ASSIGN_OR_RETURN_IMPL(ISODEX_STATUS_CONCAT(_statusor_, __LINE__), \
                               lhs, expr)

#endif  // ISODEX_CORE_STATUS_MACROS_H_
