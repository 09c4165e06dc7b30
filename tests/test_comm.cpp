// The communication layer without MPI: the single-process Comm, the message bytes, the in-process
// test ranks (tests/thread_comm.h) that the multi-rank library tests use, the launcher check.
#include <gtest/gtest.h>

#include <cstdlib>

#include "common/comm.h"
#include "thread_comm.h"

namespace glass {
namespace {

TEST(Comm, SelfIsOneRankWhoseCollectivesReturnItsInput) {
  const Comm& c = SelfComm();
  EXPECT_EQ(c.rank(), 0);
  EXPECT_EQ(c.size(), 1);
  EXPECT_TRUE(c.is_root());
  std::string b = "abc";
  ASSERT_TRUE(c.Broadcast(&b).ok());
  EXPECT_EQ(b, "abc");
  std::vector<std::string> all;
  ASSERT_TRUE(c.Gather("x", &all).ok());
  EXPECT_EQ(all, std::vector<std::string>{"x"});
  std::vector<int64_t> v = {1, -2};
  ASSERT_TRUE(c.AllReduceSum(&v).ok());
  EXPECT_EQ(v, (std::vector<int64_t>{1, -2}));
}

TEST(Comm, BytesRoundTripAndShortMessagesAreRefused) {
  ByteWriter w;
  w.Put<int32_t>(-7);
  w.Put(2.5);
  w.PutString(std::string("a\0b", 3));
  const std::string bytes = w.Take();
  ByteReader r(bytes);
  int32_t i = 0;
  double d = 0;
  std::string s;
  ASSERT_TRUE(r.Get(&i) && r.Get(&d) && r.GetBytes(&s));
  EXPECT_EQ(i, -7);
  EXPECT_EQ(d, 2.5);
  EXPECT_EQ(s, std::string("a\0b", 3));
  EXPECT_TRUE(r.done());
  EXPECT_FALSE(r.Get(&i));  // nothing left
  for (size_t cut = 0; cut < bytes.size(); ++cut) {
    const std::string part = bytes.substr(0, cut);
    ByteReader t(part);
    EXPECT_FALSE(t.Get(&i) && t.Get(&d) && t.GetBytes(&s)) << "cut at " << cut;
  }
}

TEST(Comm, ThreadRanksExchangeInRankOrder) {
  test::ThreadGroup g(3);
  std::vector<std::string> bcast(3), gathered;
  std::vector<std::vector<int64_t>> sums(3);
  std::vector<std::vector<double>> maxes(3);
  g.Run([&](int r) {
    const Comm& c = g.comm(r);
    std::string b = r == 0 ? "root" : "other";
    EXPECT_TRUE(c.Broadcast(&b).ok());
    bcast[r] = b;
    std::vector<std::string> all;
    EXPECT_TRUE(c.Gather(std::to_string(r), &all).ok());
    if (r == 0) gathered = all;
    sums[r] = {r, 10 * r};
    EXPECT_TRUE(c.AllReduceSum(&sums[r]).ok());
    maxes[r] = {static_cast<double>(-r), static_cast<double>(r)};
    EXPECT_TRUE(c.AllReduceMax(&maxes[r]).ok());
  });
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(bcast[r], "root");
    EXPECT_EQ(sums[r], (std::vector<int64_t>{3, 30}));
    EXPECT_EQ(maxes[r], (std::vector<double>{0.0, 2.0}));
  }
  EXPECT_EQ(gathered, (std::vector<std::string>{"0", "1", "2"}));
}

TEST(Comm, LauncherVariablesMarkAnMpiStart) {
  // ctest runs each test without a launcher unless the environment says otherwise.
  const bool before = LaunchedByMpi();
  setenv("PMIX_RANK", "0", 1);
  EXPECT_TRUE(LaunchedByMpi());
  unsetenv("PMIX_RANK");
  EXPECT_EQ(LaunchedByMpi(), before);
  EXPECT_GE(CoresPerRank(), 1);
  setenv("OMPI_COMM_WORLD_LOCAL_SIZE", "100000", 1);
  EXPECT_EQ(CoresPerRank(), 1);  // more ranks than cores: one each
  unsetenv("OMPI_COMM_WORLD_LOCAL_SIZE");
}

TEST(Comm, ThisBuildHasTheMpiPathWhenCMakeFoundMpi) {
#ifdef GLASS_TEST_HAVE_MPI
  EXPECT_TRUE(MpiAvailable());
#else
  EXPECT_FALSE(MpiAvailable());
  int argc = 0;
  char** argv = nullptr;
  Result<std::unique_ptr<MpiSession>> s = MpiSession::Start(&argc, &argv, 1.0);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("without MPI"), std::string::npos);
#endif
}

}  // namespace
}  // namespace glass
