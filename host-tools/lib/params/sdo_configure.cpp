#include "host-tools/lib/params/sdo_configure.hpp"

#include "host-tools/lib/params/param_text.hpp"
#include "host-tools/lib/params/sdo_client.hpp"

namespace bf::params::host {

namespace {

bool writable_value(const Entry& e) {
  const ParamDef* r = e.row;
  return r != nullptr && r->source == Source::Config && r->access == Access::Rw && r->type != PType::Str &&
         r->get != nullptr && r->set != nullptr && wire_size(e) > 0;
}

std::int64_t decode(const Entry& e, const std::vector<std::uint8_t>& d) {
  std::uint64_t u = 0;
  const std::uint32_t n = wire_size(e);
  for (std::uint32_t i = 0; i < n && i < d.size(); ++i) u |= static_cast<std::uint64_t>(d[i]) << (8 * i);
  const PType t = entry_type(e);
  if ((t == PType::I8 || t == PType::I32 || t == PType::Q16) && n < 8 && (u >> (8 * n - 1)) != 0)
    u |= ~std::uint64_t{0} << (8 * n);  // sign-extend
  return static_cast<std::int64_t>(u);
}

std::vector<std::uint8_t> encode(const Entry& e, std::int64_t v) {
  std::vector<std::uint8_t> d(wire_size(e));
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i));
  return d;
}

// The tunnel is UDP: a request or its answer can be lost (the emulated board's LAN9118 FIFO
// overflows when the host is loaded). A transfer that timed out is tried again, up to 4 times;
// an abort from the device is its answer and is not retried.
template <class F>
auto with_retries(F&& f) {
  for (int attempt = 1;; ++attempt) {
    try {
      return f();
    } catch (const SdoError& e) {
      if (e.code() != canopen::Abort::Timeout || attempt == 4) throw;
    }
  }
}

}  // namespace

SdoConfigureReport configure_over_sdo(CanLink& link, std::uint8_t node, const ParamSet& want, int timeout_ms) {
  SdoConfigureReport rep;
  SdoClient sdo(link, node, timeout_ms);
  struct Pending {
    const Entry* e;
    std::int64_t v;
  };
  std::vector<Pending> todo;
  for (const Entry& e : entries()) {
    if (!writable_value(e)) continue;
    const std::int64_t v = e.row->get(want, e.element);
    ++rep.read;
    if (decode(e, with_retries([&] { return sdo.upload(e.index, e.sub); })) != v) todo.push_back({&e, v});
  }
  for (int pass = 0; pass < 3 && !todo.empty(); ++pass) {
    std::vector<Pending> again;
    for (const Pending& p : todo) {
      try {
        with_retries([&] { sdo.download(p.e->index, p.e->sub, encode(*p.e, p.v)); });
        ++rep.written;
        rep.changed.push_back(p.e->name + " = " + format_value(*p.e, p.v));
      } catch (const SdoError&) {
        again.push_back(p);  // maybe after another row changed (cross-checks)
      }
    }
    todo = std::move(again);
  }
  for (const Pending& p : todo) {
    try {
      with_retries([&] { sdo.download(p.e->index, p.e->sub, encode(*p.e, p.v)); });
      ++rep.written;
      rep.changed.push_back(p.e->name + " = " + format_value(*p.e, p.v));
    } catch (const SdoError& err) {
      rep.refused.push_back(p.e->name + " = " + format_value(*p.e, p.v) + ": " + describe(err.code()));
    }
  }
  return rep;
}

}  // namespace bf::params::host
