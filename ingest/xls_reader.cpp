#include "ingest/xls_reader.h"

#include <freexl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>

#include "ingest/huge_pages.h"
#include "ingest/lkj_record.h"

namespace ltd::ingest {
namespace {

constexpr unsigned char kMagic[] = {0xD0, 0xCF, 0x11, 0xE0, 0xA1, 0xB1, 0x1A, 0xE1};

std::string freexl_reason(int rc) {
  switch (rc) {
    case FREEXL_INVALID_CFBF_HEADER:
    case FREEXL_CFBF_INVALID_SIGNATURE:
    case FREEXL_CFBF_INVALID_SECTOR_SIZE:
      return "not a valid .xls compound file (bad header)";
    case FREEXL_CFBF_READ_ERROR:
    case FREEXL_CFBF_SEEK_ERROR:
    case FREEXL_CFBF_EMPTY_FAT_CHAIN:
    case FREEXL_CFBF_ILLEGAL_FAT_ENTRY:
    case FREEXL_INVALID_MINI_STREAM:
    case FREEXL_CFBF_ILLEGAL_MINI_FAT_ENTRY:
      return "corrupt or truncated .xls (compound file structure)";
    case FREEXL_BIFF_INVALID_BOF:
    case FREEXL_BIFF_INVALID_SST:
    case FREEXL_BIFF_ILLEGAL_SST_INDEX:
    case FREEXL_BIFF_WORKBOOK_NOT_FOUND:
      return "corrupt .xls workbook (BIFF records)";
    case FREEXL_BIFF_ILLEGAL_SHEET_INDEX:
      return ".xls workbook has no worksheet";
    case FREEXL_INVALID_CHARACTER:
    case FREEXL_UNSUPPORTED_CHARSET:
      return ".xls text in an unsupported or invalid code page";
    case FREEXL_ILLEGAL_RK_VALUE:
      return "corrupt .xls number cell";
    case FREEXL_CRAFTED_FILE:
      return "corrupt .xls (inconsistent structure)";
    case FREEXL_INSUFFICIENT_MEMORY:
      return ".xls too large (out of memory)";
    default:
      return "cannot read .xls (freexl error " + std::to_string(rc) + ")";
  }
}

// The bytes as a file freexl can open by name, without touching the disk: a memfd
// reached as /proc/self/fd/N.
class MemFile {
 public:
  MemFile(std::string_view bytes, const std::string& file) {
    fd_ = ::memfd_create("ltd-xls", MFD_CLOEXEC);
    if (fd_ < 0) throw ParseError(file, 0, 0, "", std::string("memfd_create: ") + std::strerror(errno));
    std::size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + off, bytes.size() - off);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int err = errno;
        ::close(fd_);
        throw ParseError(file, 0, 0, "", std::string("memfd write: ") + std::strerror(err));
      }
      off += static_cast<std::size_t>(n);
    }
    path_ = "/proc/self/fd/" + std::to_string(fd_);
  }
  ~MemFile() { ::close(fd_); }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

class Workbook {
 public:
  explicit Workbook(const std::string& path, const std::string& file) {
    const int rc = freexl_open(path.c_str(), &h_);
    if (rc != FREEXL_OK) {
      close();
      throw ParseError(file, 0, 0, "", freexl_reason(rc));
    }
    // freexl 1.0.6 answers some malformed compound files with FREEXL_OK and no handle
    // (and leaks its partial workbook, ~14 KB: tests/fuzz/lsan.supp).
    if (h_ == nullptr) throw ParseError(file, 0, 0, "", "corrupt .xls (no workbook in the file)");
  }
  ~Workbook() { close(); }
  Workbook(const Workbook&) = delete;
  Workbook& operator=(const Workbook&) = delete;
  const void* handle() const { return h_; }

 private:
  void close() {
    if (h_) freexl_close(h_);
    h_ = nullptr;
  }
  const void* h_ = nullptr;
};

void append_number(std::string& out, double x) {
  char buf[40];
  if (std::isfinite(x) && x == std::trunc(x) && std::fabs(x) < 1e15) {
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(x));
    out.append(buf, r.ptr);
    return;
  }
  const auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest round trip
  out.append(buf, r.ptr);
}

void append_text(std::string& out, std::string_view t) {
  // Quoted when it could be read as more than one cell or line, or starts with '"'.
  const bool quote = t.find_first_of("\t\n\r") != std::string_view::npos ||
                     (!t.empty() && t.find_first_not_of(' ') != std::string_view::npos &&
                      t[t.find_first_not_of(' ')] == '"');
  if (!quote) {
    out.append(t);
    return;
  }
  out.push_back('"');
  for (char c : t) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
}

}  // namespace

bool is_xls(std::string_view bytes) {
  return bytes.size() >= sizeof kMagic && std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0;
}

std::string xls_to_table(std::string_view bytes, const std::string& file) {
  const MemFile mem(bytes, file);
  const Workbook wb(mem.path(), file);
  int rc = freexl_select_active_worksheet(wb.handle(), 0);
  if (rc != FREEXL_OK) throw ParseError(file, 0, 0, "", freexl_reason(rc));
  unsigned int rows = 0;
  unsigned short cols = 0;
  rc = freexl_worksheet_dimensions(wb.handle(), &rows, &cols);
  if (rc != FREEXL_OK) throw ParseError(file, 0, 0, "", freexl_reason(rc));
  std::string out;
  out.reserve(static_cast<std::size_t>(rows) * cols * 6);
  advise_huge_pages(out.data(), out.capacity());  // ~7 MB for a 65,000-row sheet
  for (unsigned int r = 0; r < rows; ++r) {
    for (unsigned short c = 0; c < cols; ++c) {
      if (c) out.push_back('\t');
      FreeXL_CellValue v;
      rc = freexl_get_cell_value(wb.handle(), r, c, &v);
      if (rc != FREEXL_OK) {
        throw ParseError(file, r + 1, c + 1, "", freexl_reason(rc));
      }
      switch (v.type) {
        case FREEXL_CELL_INT:
          out += std::to_string(v.value.int_value);
          break;
        case FREEXL_CELL_DOUBLE:
          append_number(out, v.value.double_value);
          break;
        case FREEXL_CELL_TEXT:
        case FREEXL_CELL_SST_TEXT:
        case FREEXL_CELL_DATE:
        case FREEXL_CELL_DATETIME:
        case FREEXL_CELL_TIME:
          if (v.value.text_value) append_text(out, v.value.text_value);
          break;
        default:  // FREEXL_CELL_NULL
          break;
      }
    }
    out.push_back('\n');
  }
  return out;
}

}  // namespace ltd::ingest
