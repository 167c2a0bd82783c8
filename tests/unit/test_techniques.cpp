// Techniques are modules (R9, plan/technique.h): a technique registered in a table of the test's
// own — no other edit — is picked up by the plan, run by the renderer, reported in the stats and
// counted by the memory estimate; and a module the scene does not use never runs its per-frame
// step (every built-in module wrapped in a counting decorator).
#include <gtest/gtest.h>

#include <atomic>
#include <map>

#include "technique/frame.h"
#include "test_helpers.h"

using namespace glint;
using namespace glint::test;

namespace {

constexpr uint64_t kDummyBytes = uint64_t(1) << 40;  // 1 TiB: the estimate must see it

struct DummyCounts {
  std::atomic<int> prepared{0};
  std::atomic<int> tiles{0};
};

class PreparedDummy : public PreparedTechnique {
 public:
  explicit PreparedDummy(DummyCounts& counts) : counts_(counts) {}
  bool hasTileStep() const override { return true; }
  uint64_t tileStep(const TileStep&) const override {
    ++counts_.tiles;
    return 0;
  }
  void report(RenderStats& stats, std::vector<PlannedPass>& ownPasses) const override {
    stats.counters["test.dummy.tiles"] = uint64_t(counts_.tiles.load());
    for (PlannedPass& p : ownPasses) p.reason += ": reported";
  }

 private:
  DummyCounts& counts_;
};

// Used by scenes with a light named "dummy"; binds nothing, so the image is unchanged.
class Dummy : public Technique {
 public:
  explicit Dummy(DummyCounts& counts) : counts_(counts) {}
  std::vector<PlannedPass> passes() const override { return {{"test.dummy", "a light is named dummy"}}; }
  uint64_t frameBytes(const Scene&, const RenderPlan&) const override { return kDummyBytes; }
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    ++counts_.prepared;
    frame.endPhase("test.dummy");
    return std::make_unique<PreparedDummy>(counts_);
  }

 private:
  DummyCounts& counts_;
};

TechniqueRegistry withDummy(DummyCounts& counts) {
  TechniqueRegistry r = builtinTechniques();
  r.push_back({"test.dummy", [&counts](const Scene& scene, const RenderPlan&) -> std::shared_ptr<const Technique> {
                 for (const Light& l : scene.lights)
                   if (l.name == "dummy") return std::make_shared<Dummy>(counts);
                 return nullptr;
               }});
  return r;
}

size_t passesNamed(const std::vector<PlannedPass>& passes, const std::string& name) {
  size_t n = 0;
  for (const PlannedPass& p : passes) n += p.name == name;
  return n;
}

const char* kScene = R"({"glint": 1, "film": {"width": 96, "height": 64},
  "camera": {"look_at": {"eye": [0, 2, 5], "target": [0, 0, 0]}},
  "objects": [{"shape": {"type": "sphere", "radius": 1}}, {"shape": {"type": "plane", "size": 8}, "transform": {"translate": [0, -1, 0]}}],
  "lights": [{"name": "key", "type": "point", "position": [2, 4, 3], "shadow": "shadowmap"}]})";

}  // namespace

TEST(Techniques, ARegisteredTechniqueIsPlannedRunReportedAndEstimated) {
  DummyCounts counts;
  const TechniqueRegistry registry = withDummy(counts);
  const Scene plain = sceneFromText(kScene);
  const Scene used = sceneFromText(kScene, {"lights.key.name=\"dummy\""});

  // The plan: its pass, after visibility, and its bytes in the estimate.
  const RenderPlan plan = makeRenderPlan(used, registry);
  EXPECT_EQ(passesNamed(plan.passes, "test.dummy"), 1u);
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(plan.steps.back().name, "test.dummy");
  EXPECT_EQ(estimateFrameBytes(used, plan), estimateFrameBytes(used, makeRenderPlan(used)) + kDummyBytes);
  EXPECT_EQ(passesNamed(makeRenderPlan(plain, registry).passes, "test.dummy"), 0u);

  // The render: prepared once, its tile step on every tile that has geometry, its report in the
  // stats, its phase timed; the image is the built-in render's, bit for bit.
  RenderOptions options;
  options.techniques = &registry;
  options.maxMemoryBytes = uint64_t(4) << 40;
  const RenderResult r = renderScene(used, options);
  EXPECT_EQ(counts.prepared.load(), 1);
  EXPECT_GT(counts.tiles.load(), 0);
  EXPECT_EQ(r.stats.counters.at("test.dummy.tiles"), uint64_t(counts.tiles.load()));
  bool reported = false;
  for (const PlannedPass& p : r.stats.passes) reported |= p.name == "test.dummy" && p.reason == "a light is named dummy: reported";
  EXPECT_TRUE(reported);
  bool timed = false;
  for (const auto& [name, seconds] : r.stats.phaseSeconds) timed |= name == "test.dummy";
  EXPECT_TRUE(timed);
  EXPECT_EQ(r.film.color, renderScene(used).film.color);

  // The estimate refuses the render when the technique's bytes do not fit.
  options.maxMemoryBytes = kDummyBytes / 2;
  EXPECT_THROW(renderScene(used, options), InputError);

  // A scene without the trigger never prepares it.
  counts.prepared = 0;
  options.maxMemoryBytes = 0;
  (void)renderScene(plain, options);
  EXPECT_EQ(counts.prepared.load(), 0);
}

namespace {

// Forwards to a built-in technique, counting its prepare calls.
class Counting : public Technique {
 public:
  Counting(std::shared_ptr<const Technique> inner, std::atomic<int>& count) : inner_(std::move(inner)), count_(count) {}
  std::vector<PlannedPass> passes() const override { return inner_->passes(); }
  std::string rayTracingReason() const override { return inner_->rayTracingReason(); }
  uint64_t frameBytes(const Scene& s, const RenderPlan& p) const override { return inner_->frameBytes(s, p); }
  std::unique_ptr<PreparedTechnique> prepare(Frame& frame) const override {
    ++count_;
    return inner_->prepare(frame);
  }

 private:
  std::shared_ptr<const Technique> inner_;
  std::atomic<int>& count_;
};

}  // namespace

TEST(Techniques, OnlyTheModulesASceneUsesArePrepared) {
  std::map<std::string, std::atomic<int>> counts;
  TechniqueRegistry registry;
  for (const TechniqueEntry& e : builtinTechniques()) {
    std::atomic<int>& count = counts[e.name];
    registry.push_back({e.name, [inner = e.make, &count](const Scene& s, const RenderPlan& p) -> std::shared_ptr<const Technique> {
                          std::shared_ptr<const Technique> t = inner(s, p);
                          return t ? std::make_shared<Counting>(t, count) : nullptr;
                        }});
  }
  auto prepared = [&](const Scene& scene) {
    for (auto& [name, c] : counts) c = 0;
    RenderOptions options;
    options.techniques = &registry;
    const RenderResult r = renderScene(scene, options);
    EXPECT_EQ(r.film.color, renderScene(scene).film.color);  // wrapping changes nothing
    std::map<std::string, int> out;
    for (auto& [name, c] : counts)
      if (c) out[name] = c;
    return out;
  };
  EXPECT_EQ(prepared(sceneFromText(kScene)), (std::map<std::string, int>{{"shadow.shadowmap", 1}}));
  EXPECT_EQ(prepared(sceneFromText(kScene, {"lights.key.shadow=\"none\""})), (std::map<std::string, int>{}));
  EXPECT_EQ(prepared(sceneFromText(kScene, {"lights.key.shadow=\"stencil\""})), (std::map<std::string, int>{{"shadow.stencil", 1}}));
  EXPECT_EQ(prepared(sceneFromText(kScene, {"lights.key.shadow=\"raytraced\""})), (std::map<std::string, int>{{"shadow.raytraced", 1}}));
  // Every shipped scene prepares exactly the modules whose passes its plan lists.
  for (const std::string& file : sceneFiles()) {
    SCOPED_TRACE(file);
    const Scene scene = loadScene(file);
    const RenderPlan plan = makeRenderPlan(scene, registry);
    std::map<std::string, int> expected;
    for (const PlanStep& step : plan.steps) expected[step.name] = 1;
    for (auto& [name, c] : counts) c = 0;
    RenderOptions options;
    options.techniques = &registry;
    (void)renderScene(scene, options);
    std::map<std::string, int> got;
    for (auto& [name, c] : counts)
      if (c) got[name] = c;
    EXPECT_EQ(got, expected);
  }
}
