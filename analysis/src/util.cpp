#include "analysis/util.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "build_info.hpp"

namespace silbert::analysis {

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open '" + path + "' for reading");
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL SHA-256 initialisation failed");
  std::array<char, 1 << 16> buf{};
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = in.gcount();
    if (got > 0 && EVP_DigestUpdate(ctx.get(), buf.data(), static_cast<size_t>(got)) != 1)
      throw std::runtime_error("OpenSSL SHA-256 update failed");
  }
  if (in.bad()) throw InputError("read error on '" + path + "'");
  std::array<unsigned char, EVP_MAX_MD_SIZE> md{};
  unsigned int len = 0;
  if (EVP_DigestFinal_ex(ctx.get(), md.data(), &len) != 1) throw std::runtime_error("OpenSSL SHA-256 final failed");
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(hex[md[i] >> 4]);
    out.push_back(hex[md[i] & 15]);
  }
  return out;
}

namespace {

// Why a file could not be created at `path`, in words: the directory is missing, not a directory, not writable, or
// the system's reason.
std::string why_not_creatable(const std::string& path, int err) {
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) return "directory '" + dir.string() + "' does not exist";
  if (!std::filesystem::is_directory(dir, ec)) return "'" + dir.string() + "' is not a directory";
  if (::access(dir.c_str(), W_OK) != 0) return "directory '" + dir.string() + "' is not writable";
  if (std::filesystem::is_directory(path, ec)) return "it is a directory";
  return err != 0 ? std::strerror(err) : "unknown error";
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& content) {
  // The rename would replace whatever is at `path`: only an earlier file (a regular one) may be replaced, never a
  // directory or a device (as root, `-o /dev/null` would otherwise turn the device into a file).
  {
    std::error_code ec;
    const auto st = std::filesystem::symlink_status(path, ec);
    if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
      throw OutputError("cannot write '" + path + "': it exists and is not a regular file (" +
                        (std::filesystem::is_directory(st) ? "a directory" : "a device, link or pipe") +
                        "); not replaced");
  }
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // Written, synced and closed before the rename, each step checked (a full disk shows in write, fsync or close), as
  // the simulator writes its outputs: after a crash `path` holds the old file or the whole new one.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw OutputError("cannot write '" + path + "': " + why_not_creatable(path, errno));
  auto fail = [&](int err, bool open) {
    if (open) ::close(fd);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw OutputError("cannot write '" + path + "': " + (err != 0 ? std::strerror(err) : "write failed"));
  };
  for (std::size_t done = 0; done < content.size();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : 0, true);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail(errno, true);
  if (::close(fd) != 0) fail(errno, false);
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    std::filesystem::remove(tmp, ec2);
    throw OutputError("cannot write '" + path + "': " + ec.message());
  }
}

void write_output(const std::string& path, const std::string& content) {
  if (!path.empty()) {
    write_file_atomic(path, content);
    return;
  }
  errno = 0;
  const bool ok = std::fwrite(content.data(), 1, content.size(), stdout) == content.size();
  const bool flushed = std::fflush(stdout) == 0;
  if (!ok || !flushed || std::ferror(stdout)) {
    const int err = errno;
    throw OutputError(std::string("cannot write to standard output: ") +
                      (err != 0 ? std::strerror(err) : "write failed"));
  }
}

nlohmann::json build_json() {
  return {{"git_commit", build_info::git_commit},
          {"git_dirty", build_info::git_dirty},
          {"git_diff_sha256", build_info::git_diff_sha256},
          {"compiler", build_info::compiler},
          {"cxx_flags", build_info::cxx_flags},
          {"build_type", build_info::build_type},
          {"hdf5_version", build_info::hdf5_version},
          {"gsl_version", build_info::gsl_version}};
}

}  // namespace silbert::analysis
