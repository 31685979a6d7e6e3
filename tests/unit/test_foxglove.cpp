// The Foxglove WebSocket protocol's frames, byte for byte as the spec lays them out, and the client
// ops this server reads, with what it refuses.
#include <gtest/gtest.h>

#include "foxglove_protocol.hpp"

using namespace mri::foxglove;

TEST(FoxgloveProtocol, MessageDataIsOpcodeSubscriptionTimeAndPayloadLittleEndian) {
  const std::uint8_t payload[] = {0x00, 0x01, 0x00, 0x00, 0xab};
  const std::string f = message_data(0x01020304u, 0x1122334455667788ull, payload, sizeof payload);
  ASSERT_EQ(f.size(), 1u + 4 + 8 + 5);
  const std::string want("\x01\x04\x03\x02\x01\x88\x77\x66\x55\x44\x33\x22\x11\x00\x01\x00\x00\xab", 18);
  EXPECT_EQ(f, want);
  EXPECT_EQ(time_frame(1), std::string("\x02\x01\x00\x00\x00\x00\x00\x00\x00", 9));
}

TEST(FoxgloveProtocol, TheServerAnnouncesItselfAndItsChannels) {
  const Json info = Json::parse(server_info("mri", {"clientPublish", "time"}, "s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["capabilities"], (Json{"clientPublish", "time"}));
  EXPECT_EQ(info["supportedEncodings"], Json{"cdr"});
  Channel c;
  c.id = 3;
  c.topic = "/mri/robot/odometry";
  c.encoding = "cdr";
  c.schema_name = "nav_msgs/msg/Odometry";
  c.schema = "std_msgs/Header header\n";
  const Json adv = Json::parse(advertise({c}));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 1u);
  EXPECT_EQ(adv["channels"][0]["id"], 3);
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "ros2msg");
  EXPECT_EQ(adv["channels"][0]["schema"], "std_msgs/Header header\n");
  EXPECT_EQ(Json::parse(status(Level::error, "no"))["level"], 2);
}

TEST(FoxgloveProtocol, ClientOpsAreReadAndWhatIsWrongIsSaid) {
  std::string err;
  auto sub = parse_client_op(R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":5},{"id":1,"channelId":6}]})", err);
  ASSERT_TRUE(sub);
  EXPECT_EQ(sub->kind, ClientOp::Kind::subscribe);
  ASSERT_EQ(sub->subscriptions.size(), 2u);
  EXPECT_EQ(sub->subscriptions[1].channel_id, 6u);
  auto unsub = parse_client_op(R"({"op":"unsubscribe","subscriptionIds":[1]})", err);
  ASSERT_TRUE(unsub);
  EXPECT_EQ(unsub->ids, std::vector<std::uint32_t>{1});
  auto adv = parse_client_op(R"({"op":"advertise","channels":[{"id":7,"topic":"/mri/planning/goal","encoding":"cdr","schemaName":"mri_msgs/msg/Goal"}]})", err);
  ASSERT_TRUE(adv);
  EXPECT_EQ(adv->channels[0].schema_name, "mri_msgs/msg/Goal");
  auto other = parse_client_op(R"({"op":"getParameters","parameterNames":[]})", err);
  ASSERT_TRUE(other);
  EXPECT_EQ(other->kind, ClientOp::Kind::other);
  // Refused, each with its reason.
  EXPECT_FALSE(parse_client_op("[1,2]", err));
  EXPECT_EQ(err, "not a JSON object");
  EXPECT_FALSE(parse_client_op(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":5}]})", err));
  EXPECT_NE(err.find("unsigned"), std::string::npos);
  EXPECT_FALSE(parse_client_op(R"({"op":"subscribe"})", err));
  EXPECT_NE(err.find("must be a list"), std::string::npos);
  EXPECT_FALSE(parse_client_op(R"({"op":"advertise","channels":[{"id":1,"topic":"/x"}]})", err));
  EXPECT_FALSE(parse_client_op(R"({"op":"unsubscribe","subscriptionIds":[5000000000]})", err));
}

TEST(FoxgloveProtocol, AClientMessageIsOpcodeOneChannelAndPayload) {
  std::string err;
  auto m = parse_client_binary(std::string("\x01\x07\x00\x00\x00\x00\x01\x00\x00", 9), err);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->channel_id, 7u);
  EXPECT_EQ(m->payload, (std::vector<std::uint8_t>{0, 1, 0, 0}));
  EXPECT_FALSE(parse_client_binary("", err));
  EXPECT_FALSE(parse_client_binary(std::string("\x02\x00\x00\x00\x00", 5), err));
  EXPECT_NE(err.find("opcode 2"), std::string::npos);
  EXPECT_FALSE(parse_client_binary(std::string("\x01\x07\x00", 3), err));
}
