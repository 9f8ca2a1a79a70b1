#include "firmware/rsi/rsi_formatter.hpp"

#include "firmware/rsi/rsi_number.hpp"

namespace bf::rsi {
namespace {

// Appends to a bounded buffer; once anything does not fit, everything after is refused.
class Writer {
 public:
  explicit Writer(std::span<char> out) : out_(out) {}
  void put(std::string_view s) {
    if (failed_ || out_.size() - n_ < s.size()) {
      failed_ = true;
      return;
    }
    for (char c : s) out_[n_++] = c;
  }
  void number(fx::q16 v) {
    char tmp[kMaxFormattedQ16];
    const std::size_t len = format_q16_4dp(v, tmp);
    put({tmp, len});
  }
  void attr(std::string_view name, fx::q16 v) {
    put(" ");
    put(name);
    put("=\"");
    number(v);
    put("\"");
  }
  std::size_t result() const { return failed_ ? 0 : n_; }

 private:
  std::span<char> out_;
  std::size_t n_ = 0;
  bool failed_ = false;
};

bool valid_ipoc(const Ipoc& ipoc) {
  if (ipoc.len == 0 || ipoc.len > kMaxIpoc) return false;
  for (char c : ipoc.view())
    if (!(c > ' ' && c <= '~' && c != '<' && c != '>' && c != '&' && c != '"' && c != '\'')) return false;
  return true;
}

}  // namespace

std::size_t format_sen(const SenType& type, const SenReply& r, const Ipoc& ipoc, std::span<char> out) {
  SenType check;
  if (!check.set(type.view()) || !valid_ipoc(ipoc)) return 0;
  Writer w(out);
  w.put("<Sen Type=\"");
  w.put(type.view());
  w.put("\">");
  if (r.rkorr_enabled) {
    w.put("<RKorr");
    w.attr("X", r.rkorr.x);
    w.attr("Y", r.rkorr.y);
    w.attr("Z", r.rkorr.z);
    w.attr("A", r.rkorr.a);
    w.attr("B", r.rkorr.b);
    w.attr("C", r.rkorr.c);
    w.put("/>");
  }
  if (r.ak_enabled) {
    static constexpr std::array<std::string_view, 6> kNames{"A1", "A2", "A3", "A4", "A5", "A6"};
    w.put("<AK");
    for (std::size_t i = 0; i < 6; ++i) w.attr(kNames[i], r.ak.v[i]);
    w.put("/>");
  }
  if (r.stop) w.put("<Stop>1</Stop>");
  w.put("<IPOC>");
  w.put(ipoc.view());
  w.put("</IPOC></Sen>");
  return w.result();
}

}  // namespace bf::rsi
