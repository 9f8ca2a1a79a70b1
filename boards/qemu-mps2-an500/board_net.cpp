#include "boards/qemu-mps2-an500/board_net.hpp"

namespace bf::mps2 {

BoardNet* board_net_init() {
  static Lan9118 eth;
  static net::NetConfig cfg = board_net_config();
  if (!eth.init(cfg.mac)) return nullptr;
  static BoardUdp udp(eth, cfg);
  static net::UdpChannel<Lan9118> tunnel(udp, 1);
  static BoardCan can(tunnel, net::CanTunnelConfig{});
  static BoardNet net{eth, udp, can};
  (void)udp.resolve(kHostIp);
  return &net;
}

}  // namespace bf::mps2
