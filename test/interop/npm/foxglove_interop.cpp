// Our Foxglove bridge against @foxglove/ws-protocol's client (see README.md here).
//
//   foxglove_interop <node> <node_modules> <foxglove_client.mjs>
//
// Runs a graph (an Imu publisher + cornfusion::foxglove::Bridge on a free localhost port), starts the Node
// client, publishes Imu messages (message k: frame_id "imu_<k>", linear_acceleration.z = k / 4,
// orientation_covariance[4] = k + 0.5) until the client has decoded 5 of them, and checks each line the
// client printed against the formula. Exit 1 with what differs.
#include <array>
#include <atomic>
#include <cstdio>
#include <iostream>
#include <string>
#include <thread>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cornfusion/runtime/container.hpp"
#include "cornfusion/runtime/loader.hpp"
#include "sensor_msgs/msg/Imu.h"

using namespace cornfusion;

namespace {

class Source : public runtime::Component {
 public:
  explicit Source(const runtime::ComponentContext& ctx) : Component(ctx) {
    imu = publisher<sensor_msgs::msg::Imu>("/imu/data", runtime::Qos::sensor_data());
  }
  runtime::Publisher<sensor_msgs::msg::Imu> imu;
};

[[noreturn]] void fail(const std::string& m) {
  std::cerr << "FAIL: " << m << "\n";
  std::exit(1);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) fail("usage: foxglove_interop <node> <node_modules> <foxglove_client.mjs>");
  runtime::load_component_libraries({CORNFUSION_COMPONENT_DIR});
  uint16_t port = 0;
  {
    // A port nobody listens on now: bind to 0 on localhost, read it back, close.
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      fail("no free port");
    }
    port = ntohs(a.sin_port);
    ::close(fd);
  }
  runtime::ContainerOptions co;
  co.dds.enabled = false;
  co.diagnostics_period_s = 0.0;
  runtime::Container c(co);
  runtime::ComponentOptions so;
  so.name = "source";
  auto& src = c.add<Source>(so);
  runtime::ComponentOptions bo;
  bo.name = "bridge";
  bo.parameters = {{"port", static_cast<int64_t>(port)}, {"discovery_period_s", 0.01}};
  c.add("cornfusion::foxglove::Bridge", bo);
  c.start();
  const std::string cmd = std::string(argv[1]) + " " + argv[3] + " " + argv[2] + " " + std::to_string(port) + " 5";
  std::FILE* node = ::popen(cmd.c_str(), "r");
  if (!node) fail("cannot run " + cmd);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    // Publishes until the client is done; the client subscribes when it can and decodes what then comes.
    for (int k = 0; !stop.load(); ++k) {
      sensor_msgs::msg::Imu m;
      m.header().frame_id("imu_" + std::to_string(k));
      m.linear_acceleration().z(k / 4.0);
      m.orientation_covariance()[4] = k + 0.5;
      src.imu.publish(std::move(m));
      runtime::Container::wait_for([&] { return stop.load(); }, std::chrono::milliseconds(20));  // ~50 Hz
    }
  });
  std::array<char, 4096> line{};
  int decoded = 0;
  bool done = false;
  std::string failure;
  while (std::fgets(line.data(), line.size(), node)) {
    std::string s(line.data());
    std::cout << "node: " << s;
    if (s.rfind("FAIL", 0) == 0) failure = s;
    if (s.rfind("done", 0) == 0) done = true;
    if (s.empty() || s[0] != '{') continue;
    const auto j = nlohmann::json::parse(s);
    const std::string frame = j["frame_id"];
    const int k = std::stoi(frame.substr(4));
    if (frame != "imu_" + std::to_string(k) || j["z"].get<double>() != k / 4.0 || j["cov4"].get<double>() != k + 0.5) {
      failure = "decoded values differ from message " + std::to_string(k) + ": " + s;
    }
    ++decoded;
  }
  const int rc = ::pclose(node);
  stop = true;
  publisher.join();
  if (!failure.empty()) fail(failure);
  if (rc != 0 || !done || decoded != 5) fail("the client exited with " + std::to_string(rc) + " after " + std::to_string(decoded) + " messages");
  std::cout << "OK: @foxglove/ws-protocol decoded 5 messages from the bridge, values as published\n";
  return 0;
}
