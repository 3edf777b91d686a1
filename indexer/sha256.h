// SHA-256 (FIPS 180-4) of byte strings and files: the content identity of
// indexed model files (an unchanged file is not indexed again).
#ifndef ISODEX_INDEXER_SHA256_H_
#define ISODEX_INDEXER_SHA256_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace isodex {

// Incremental hasher: Update any number of times, then Hex once.
class Sha256 {
 public:
  Sha256();
  void Update(const void* data, size_t size);
  void Update(std::string_view bytes) { Update(bytes.data(), bytes.size()); }
  // The digest as 64 lowercase hex characters. Ends the hashing: further
  // Update or Hex calls are programmer errors.
  std::string Hex();

 private:
  void Block(const uint8_t* block);
  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> buffer_;
  size_t buffered_ = 0;
  uint64_t length_ = 0;  // bytes hashed so far
  bool finished_ = false;
};

// Lowercase hex digest of `bytes`.
std::string Sha256Hex(std::string_view bytes);

// Lowercase hex digest of the content of the file at `path`. Errors name
// the file: NotFound when missing, InvalidArgument when it is not a regular
// file (a directory, a FIFO: never opened, so a FIFO cannot block),
// PermissionDenied when it cannot be opened, Unavailable on a read error.
absl::StatusOr<std::string> Sha256OfFile(const std::string& path);

}  // namespace isodex

#endif  // ISODEX_INDEXER_SHA256_H_
