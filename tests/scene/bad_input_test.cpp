// Regression tests of the reliability review (docs/reliability.md): every class of bad input,
// damaged file and run that goes wrong, with the examples that were found and their neighbours.
// Each must end with a clear message and the documented exit code (2 bad input, 3 unstable run),
// never a crash, a silent default or an AOR written as if nothing happened.
#include "core/atomic_file.h"
#include "core/error.h"
#include "io/binary.h"
#include "io/checkpoint.h"
#include "io/h5file.h"
#include "scene/case.h"
#include "scene/runner.h"
#include "shapes/mesh_io.h"
#include "support/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace ss {
namespace {

namespace fs = std::filesystem;

struct Cmd {
  int rc = 0;
  std::string out;
};

Cmd app(const std::string& args) {
  Cmd c;
  c.rc = test::run_command(std::string(SS_APP) + " " + args + " 2>&1", &c.out);
  return c;
}

void write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// A custom scene of two TC105 clumps (or spheres) above a floor, with `extra` TOML appended.
std::string two_bodies_case(const std::string& extra, const std::string& shape = "clump",
                            const std::string& bodies = "", const std::string& scene_extra = "") {
  std::string s = R"([run]
device = "custom"
shape = ")" + shape + R"("
[particle]
sphere_radius = "tc105:particle.sphere_radius"
sphere_centres = "tc105:particle.sphere_centres"
density = "tc105:particle.density"
[contact]
kt_over_kn = 0.8235
shear_modulus = "tc105:material.resin_stiffness.shear_modulus"
[contact.particle_particle]
kn = 6.0e4
friction_deg = 35.5
restitution = 0.809
[contact.particle_wall]
kn = 6.0e4
friction_deg = 27.2
restitution = 0.79
[rest]
speed = 0.005
[scene]
duration = 0.05
)" + scene_extra + R"(
[[scene.walls]]
name = "floor"
kind = "panel"
centre = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
u = [1.0, 0.0, 0.0]
half_size = [0.05, 0.05]
)";
  s += bodies.empty() ? "[[scene.bodies]]\nposition = [0.0, 0.0, 0.01]\n"
                        "[[scene.bodies]]\nposition = [0.02, 0.0, 0.01]\n"
                      : bodies;
  return s + extra;
}

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = test::temp_dir("badinput"); }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return dir_ + "/" + name; }
  std::string dir_;
};

// ------------------------------------------------------------------------------------ crashes

TEST_F(BadInput, MeshFaceIndexBeyondTheVerticesIsAnError) {
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
  try {
    parse_mesh(obj, "m.obj", "obj");
    FAIL() << "accepted";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("m.obj:4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("7"), std::string::npos) << e.what();
  }
  const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n";
  EXPECT_THROW(parse_mesh(off, "m.off", "off"), RuntimeError);
  // Through the program: the chosen level set names the file and the line; a clump case whose
  // (unchosen) level-set table names the same file is not affected.
  write(file("bad.obj"), obj);
  const std::string sets = " --set shape.levelset.source=mesh --set shape.levelset.mesh_file=" +
                           file("bad.obj") + " --particles 30";
  Cmd c = app("info --shape levelset" + sets);
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("bad.obj:4"), std::string::npos) << c.out;
  c = app("info --shape clump" + sets);
  EXPECT_EQ(c.rc, 0) << c.out;
}

TEST_F(BadInput, MeshNumbersAreCheckedWithTheirLine) {
  auto msg = [](const std::string& text, const std::string& ext) -> std::string {
    try {
      parse_mesh(text, "f." + ext, ext);
    } catch (const RuntimeError& e) {
      return e.what();
    }
    return "";
  };
  // Non-numeric coordinates are no longer read as zeros; non-numeric indices name the token.
  EXPECT_NE(msg("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "off").find("f.off:4"), std::string::npos);
  EXPECT_NE(msg("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 one 2\n", "off").find("'one'"), std::string::npos);
  EXPECT_NE(msg("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "obj").find("f.obj:2"), std::string::npos);
  EXPECT_NE(msg("OFF\n99999999999 1 0\n", "off").find("more than the file holds"), std::string::npos);
  EXPECT_NE(msg("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "obj").find("degenerate"), std::string::npos);
  EXPECT_NE(msg("", "obj").find("no triangles"), std::string::npos);
  EXPECT_NE(msg("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n", "stl")
                .find("exactly three"),
            std::string::npos);
  // An open surface where a solid is needed.
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_NO_THROW(parse_mesh(tri, "t.obj", "obj"));
  try {
    parse_mesh(tri, "t.obj", "obj", MeshNeeds{.closed = true});
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("not a closed"), std::string::npos) << e.what();
  }
}

TEST_F(BadInput, BinaryAndAsciiStlGiveTheSameClosedMesh) {
  // A tetrahedron, outward faces.
  const Vec3 p[4] = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::string ascii = "solid t\n", bin(80, ' ');
  const std::uint32_t n = 4;
  bin.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : f) {
    ascii += "facet normal 0 0 0\nouter loop\n";
    bin.append(12, '\0');
    for (int k = 0; k < 3; ++k) {
      const Vec3& v = p[t[k]];
      ascii += "vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
      const float xyz[3] = {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
      bin.append(reinterpret_cast<const char*>(xyz), 12);
    }
    bin.append(2, '\0');
    ascii += "endloop\nendfacet\n";
  }
  ascii += "endsolid t\n";
  const Mesh a = parse_mesh(ascii, "a.stl", "stl", MeshNeeds{.closed = true});
  const Mesh b = parse_mesh(bin, "b.stl", "stl", MeshNeeds{.closed = true});
  EXPECT_EQ(a.vertices.size(), 4u);
  EXPECT_EQ(b.vertices.size(), 4u);
  EXPECT_NEAR(a.signed_volume(), 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(b.signed_volume(), 1.0 / 6.0, 1e-7);
}

TEST_F(BadInput, CheckpointWithAnIndexOutOfRangeIsRefused) {
  CaseOverrides o;
  o.device = "II";
  o.particles = 60;
  const CaseSetup c = resolve_case(o);
  Trial t(c);
  RunControl rc;
  rc.stop_after_steps = 200;
  ASSERT_FALSE(t.run(rc));
  ASSERT_GT(t.world().pp.size(), 0u);
  // Written with a valid checksum but a contact row naming an element that does not exist.
  World& w = t.world();
  const auto saved = w.pp.a[0];
  w.pp.a[0] = static_cast<std::uint32_t>(w.elems.size() + 5);
  const std::string ck = file("bad.ckpt");
  t.checkpoint(ck);
  w.pp.a[0] = saved;
  Trial r(c);
  try {
    r.resume(ck);
    FAIL() << "accepted";
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  // A zero quaternion, and a body moved away from its elements.
  w.bodies.q[3] = Quat(0, 0, 0, 0);
  t.checkpoint(ck);
  w.bodies.q[3] = Quat::Identity();
  EXPECT_THROW(Trial(c).resume(ck), RuntimeError);
  w.update_elements(3);
  w.bodies.x[4] += Vec3(1, 0, 0);
  t.checkpoint(ck);
  try {
    Trial(c).resume(ck);
    FAIL();
  } catch (const RuntimeError& e) {
    EXPECT_NE(std::string(e.what()).find("not where its pose"), std::string::npos) << e.what();
  }
}

TEST_F(BadInput, DamagedCheckpointsAndResultsAreRefusedNotRead) {
  CaseOverrides o;
  o.device = "II";
  o.particles = 40;
  const CaseSetup c = resolve_case(o);
  Trial t(c);
  RunControl rc;
  rc.stop_after_steps = 100;
  ASSERT_FALSE(t.run(rc));
  const std::string ck = file("c.ckpt");
  t.checkpoint(ck);
  const std::string good = read_file(ck);
  std::mt19937_64 rng(7);
  for (int k = 0; k < 40; ++k) {
    std::string bad = good;
    if (k % 4 == 0) {
      bad.resize(rng() % bad.size());  // truncated
    } else {
      bad[rng() % bad.size()] ^= static_cast<char>(1 + rng() % 255);  // a flipped byte
    }
    write(ck, bad);
    EXPECT_THROW(Trial(c).resume(ck), RuntimeError) << "damage " << k;
  }
  // A result file: any flipped byte or truncation is refused by the reader (and by report),
  // before libhdf5 sees it.
  const std::string res = file("r.h5");
  {
    io::H5Writer h(res);
    io::write_trial(h, "/", t.record());
    h.commit();
  }
  const std::string rgood = read_file(res);
  for (int k = 0; k < 30; ++k) {
    std::string bad = rgood;
    if (k % 5 == 0) bad.resize(rng() % bad.size());
    else bad[rng() % bad.size()] ^= static_cast<char>(1 + rng() % 255);
    write(res, bad);
    EXPECT_THROW(io::H5Reader r(res), RuntimeError) << "damage " << k;
  }
  write(res, rgood);
  const Cmd ok = app("report " + res + " --csv " + file("s.csv"));
  EXPECT_EQ(ok.rc, 0) << ok.out;
  std::string bad = rgood;
  bad[bad.size() / 2] ^= 0x40;
  write(res, bad);
  const Cmd r = app("report " + res + " --csv " + file("s.csv"));
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("corrupt"), std::string::npos) << r.out;
}

TEST_F(BadInput, ReportChecksTheLayoutAndNeverOverwritesItsInput) {
  const std::string f = file("reshaped.h5");
  {
    io::H5Writer h(f);
    h.group("/run");
    const std::vector<double> xyz(6, 0.1);
    const std::vector<std::int32_t> body = {0, 1, 2, 3};  // longer than the rows
    h.dataset("/spheres/final", {2, 3}, xyz.data());
    h.dataset("/spheres/body", {4}, body.data());
    h.commit();
  }
  Cmd c = app("report " + f + " --csv " + file("o.csv"));
  EXPECT_EQ(c.rc, 1) << c.out;
  EXPECT_NE(c.out.find("N x 3"), std::string::npos) << c.out;
  // An HDF5 file named .csv: the default output would be the input itself.
  const std::string named = file("x.csv");
  fs::copy_file(f, named);
  const std::string before = read_file(named);
  c = app("report " + named);
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_EQ(read_file(named), before);
}

TEST_F(BadInput, KeysNestedTooDeepAreRefusedBeforeParsing) {
  std::string deep = "a";
  for (int k = 0; k < 50000; ++k) deep += ".a";
  write(file("deep.toml"), deep + " = 1\n");
  Cmd c = app("info --case " + file("deep.toml"));
  EXPECT_EQ(c.rc, 2) << c.out.substr(0, 300);
  EXPECT_NE(c.out.find("more than 32 dotted parts"), std::string::npos) << c.out.substr(0, 300);
  c = app("info --set " + deep + "=1");
  EXPECT_EQ(c.rc, 2) << c.out.substr(0, 300);
  EXPECT_NE(c.out.find("--set"), std::string::npos);
  // Inline tables and arrays nested past the parser's limit are refused by it, cleanly.
  std::string arr = "x = ";
  for (int k = 0; k < 50000; ++k) arr += "[";
  write(file("arr.toml"), arr + "\n");
  c = app("info --case " + file("arr.toml"));
  EXPECT_EQ(c.rc, 2) << c.out.substr(0, 300);
}

TEST_F(BadInput, FullDiskLeavesTheOldResultAndDoesNotCrash) {
  const std::string mnt = file("tiny");
  fs::create_directories(mnt);
  if (test::run_command("mount -t tmpfs -o size=24k tmpfs " + mnt + " 2>/dev/null") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root): the full-disk case is checked "
                    "by scripts/fault_injection.py where it can";
  const std::string out = mnt + "/r.h5";
  write(out, "old result");
  // Refused before the run: the estimate of the result's size does not fit.
  Cmd c = app("--particles 60 --threads 1 --quiet --out " + out);
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("free"), std::string::npos) << c.out;
  EXPECT_EQ(read_file(out), "old result");
  // Where only the write finds out: a clean error naming the disk, no crash, the old file intact.
  std::string big(30 * 1024, 'x');
  EXPECT_THROW(write_file_atomic(out, big), RuntimeError);
  EXPECT_EQ(read_file(out), "old result");
  EXPECT_FALSE(fs::exists(out + ".tmp"));
  test::run_command("umount " + mnt);
}

// ---------------------------------------------------------------------- silently ignored input

TEST_F(BadInput, NegativeCountsAndSeedsAreRefused) {
  for (const char* a : {"--particles -1", "--seed -1", "run --threads -1", "--threads -2",
                              "--particles 0", "--trials 0", "info --particles -1"}) {
    const std::string args = a;
    const Cmd r = app(args + (args.rfind("info", 0) == 0 ? "" : " --out " + file("n.h5")));
    EXPECT_EQ(r.rc, 2) << a << ": " << r.out;
    EXPECT_FALSE(fs::exists(file("n.h5"))) << a;
  }
}

TEST_F(BadInput, UnknownKeysAnywhereAreRefused) {
  // Under the table of a shape that is not chosen.
  CaseOverrides o;
  o.device = "II";
  o.particles = 300;
  o.sets = {"shape.potential.rounding_radus=0.001"};
  EXPECT_THROW(resolve_case(o), ConfigError);
  // An empty unknown table, and a quoted dotted key that looks like a real one.
  write(file("empty.toml"), "[run]\nshape = \"clump\"\n[nonsense]\n");
  Cmd c = app("info --case " + file("empty.toml"));
  EXPECT_EQ(c.rc, 2) << c.out;
  const std::string base = read_file(std::string(SS_SOURCE_DIR) + "/cases/device2.toml");
  write(file("quoted.toml"), "\"contact.normal\" = \"hertz\"\n" + base);
  c = app("info --particles 300 --case " + file("quoted.toml"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("quoted key"), std::string::npos) << c.out;
  // A value outside its range in an unchosen table is still a bad case.
  o.sets = {"shape.levelset.node_count=1"};
  EXPECT_THROW(resolve_case(o), ConfigError);
}

TEST_F(BadInput, ResumeRefusesOptionsItWouldIgnore) {
  write(file("c.ckpt"), "x");
  for (const std::string& a : {"--case " + std::string(SS_SOURCE_DIR) + "/cases/device2.toml",
                              std::string("--set contact.normal=hertz"), std::string("--shape sphere"),
                              std::string("--seed 4"), std::string("--trials 3")}) {
    const Cmd c = app("--resume " + file("c.ckpt") + " " + a);
    EXPECT_EQ(c.rc, 2) << a << ": " << c.out;
    EXPECT_NE(c.out.find("--resume"), std::string::npos) << c.out;
  }
}

// ---------------------------------------------------------------------------- nonsense accepted

TEST_F(BadInput, PotentialPlanesThatBoundNothingAreRefused) {
  CaseOverrides o;
  o.device = "II";
  o.particles = 300;
  o.shape = "potential";
  o.sets = {"shape.potential.geometry=planes", "shape.potential.sphere_blend=given",
            "shape.potential.k=0", "shape.potential.rounding_radius=0.001",
            "shape.potential.normals=[[1,0,0],[-1,0,0],[0,1,0],[0,-1,0]]",
            "shape.potential.offsets=[0.002,0.002,0.002,0.002]"};
  try {
    resolve_case(o);
    FAIL() << "a prism open along z was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("do not enclose"), std::string::npos) << e.what();
  }
  o.sets[4] = "shape.potential.normals=[[1,0,0],[-1,0,0],[0,1,0],[0,-1,0],[0,0,1],[0,0,-1]]";
  o.sets[5] = "shape.potential.offsets=[0.002,0.002,0.002,0.002,0.002,0.002]";
  EXPECT_NO_THROW(resolve_case(o));
}

TEST_F(BadInput, OverlappingOrTooFastPlacedBodiesAreRefused) {
  // Half a radius of overlap between two placed clumps.
  write(file("ov.toml"), two_bodies_case("", "clump",
                                         "[[scene.bodies]]\nposition = [0.0, 0.0, 0.01]\n"
                                         "[[scene.bodies]]\nposition = [0.0015, 0.0, 0.01]\n"));
  Cmd c = app("--case " + file("ov.toml") + " --quiet --threads 1 --out " + file("r.h5"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("overlaps"), std::string::npos) << c.out;
  EXPECT_FALSE(fs::exists(file("r.h5")));
  // A clump at 100 m/s at a panel would pass through it in a step or two.
  write(file("fast.toml"), two_bodies_case("", "clump",
                                           "[[scene.bodies]]\nposition = [0.0, 0.0, 0.02]\n"
                                           "velocity = [0.0, 0.0, -100.0]\n"));
  c = app("--case " + file("fast.toml") + " --quiet --threads 1 --out " + file("r.h5"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("pass through"), std::string::npos) << c.out;
}

TEST_F(BadInput, ARunThatBlowsUpStopsWithExitThreeAndAFailedResult) {
  // Above the stable step with --force: energy from nowhere, caught at the first check.
  write(file("ok.toml"), two_bodies_case("[time]\ndt_fraction = 8.0\n", "clump",
                                         "[[scene.bodies]]\nposition = [0.0, 0.0, 0.0075]\n"
                                         "[[scene.bodies]]\nposition = [0.015, 0.0, 0.0075]\n"
                                         "[[scene.bodies]]\nposition = [0.0, 0.015, 0.0075]\n"));
  const std::string out = file("blow.h5");
  Cmd c = app("--case " + file("ok.toml") + " --force --threads 1 --quiet --out " + out);
  EXPECT_EQ(c.rc, 3) << c.out;
  EXPECT_NE(c.out.find("unstable"), std::string::npos) << c.out;
  ASSERT_TRUE(fs::exists(out)) << c.out;
  io::H5Reader r(out);
  EXPECT_EQ(r.attr_string("/run", "status"), "failed");
  EXPECT_FALSE(r.exists("/measure/aor"));
  // The same scene at the default step runs to the end.
  write(file("fine.toml"), two_bodies_case(""));
  c = app("--case " + file("fine.toml") + " --threads 1 --quiet --out " + file("fine.h5"));
  EXPECT_EQ(c.rc, 0) << c.out;
  EXPECT_EQ(io::H5Reader(file("fine.h5")).attr_string("/run", "status"), "completed");
}

TEST_F(BadInput, AJammedHopperIsAFailedTrialNotAnAngle) {
  // 50 particles in the reduced Device II: with seed 10 the hopper arches and holds 43 of them;
  // before, such a trial reported an AOR of 76 deg with no warning. Which seeds arch is a chance
  // of the trajectory (10, 20, 24 and 29 of the first 30 at the build that chose seed 10; seed 3
  // until the rotation increment's series): a change of the trajectory's bits may need another.
  const std::string out = file("jam.h5");
  const Cmd c = app("--particles 50 --seed 10 --threads 1 --quiet --out " + out);
  EXPECT_EQ(c.rc, 3) << c.out;
  EXPECT_NE(c.out.find("hopper jammed"), std::string::npos) << c.out;
  io::H5Reader r(out);
  EXPECT_EQ(r.attr_string("/run", "status"), "failed");
  EXPECT_FALSE(r.exists("/measure/aor"));
}

TEST_F(BadInput, HangProneValuesAreRefused) {
  for (const char* s : {"rest.check_interval=1e6", "time.dt_fraction=1e-12",
                              "time.dt=1e-15", "output.series_interval=1e-12",
                              "stages.settle_max_time=1e9", "shape.levelset.voxel_fraction=1e-5"}) {
    CaseOverrides o;
    o.device = "II";
    o.particles = 300;
    o.sets = {s};
    EXPECT_THROW(resolve_case(o), ConfigError) << s;
  }
}

// -------------------------------------------------------------------------------------- resume

TEST_F(BadInput, CustomSceneWithoutASinkResumesAndLeavesNoCaseFile) {
  write(file("s.toml"), two_bodies_case(""));
  const std::string ck = file("s.ckpt");
  Cmd c = app("--case " + file("s.toml") + " --threads 1 --quiet --stop-after 300 --checkpoint " + ck +
              " --out " + file("s.h5"));
  EXPECT_EQ(c.rc, 4) << c.out;
  ASSERT_TRUE(fs::exists(ck));
  c = app("--resume " + ck + " --threads 1 --quiet --out " + file("s.h5"));
  EXPECT_EQ(c.rc, 0) << c.out;
  EXPECT_FALSE(fs::exists(ck + ".case.toml"));
  EXPECT_TRUE(fs::exists(file("s.h5")));
}

// ------------------------------------------------------------------- results lost after a run

TEST_F(BadInput, OutputsAreCheckedBeforeTheFirstStep) {
  fs::create_directories(file("adir"));
  Cmd c = app("--particles 30 --out " + file("adir"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("is a directory"), std::string::npos) << c.out;
  c = app("--particles 30 --out " + file("o.h5") + " --checkpoint " + file("o.h5"));
  EXPECT_EQ(c.rc, 2) << c.out;
  c = app("--particles 30 --stop-after 100 --out " + file("o.h5"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("--checkpoint"), std::string::npos) << c.out;
  // A NUL (or any control character) in the label is refused while the case is read.
  CaseOverrides o;
  o.device = "II";
  o.particles = 300;
  o.sets = {"run.label=\"a\\u0000b\""};
  EXPECT_THROW(resolve_case(o), ConfigError);
  o.sets = {"run.label=\"two\\nlines\""};
  EXPECT_THROW(resolve_case(o), ConfigError);
}

// ---------------------------------------------------------------------------- misleading text

TEST_F(BadInput, MessagesNameTheRightKeyAndAShortValue) {
  auto msg = [](const std::string& set) -> std::string {
    CaseOverrides o;
    o.device = "II";
    o.particles = 300;
    o.sets = {set};
    try {
      resolve_case(o);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  for (const char* v : {"1e300", "1e-300"}) {
    const std::string m = msg(std::string("particle.sphere_radius=") + v);
    EXPECT_NE(m.find("key 'particle.sphere_radius'"), std::string::npos) << m;
    EXPECT_LT(m.size(), 300u) << m;
  }
  Cmd c = app("info --case " + dir_);
  EXPECT_EQ(c.rc, 2);
  EXPECT_NE(c.out.find("is a directory"), std::string::npos) << c.out;
  c = app("info --set ..=1");
  EXPECT_EQ(c.rc, 2);
  EXPECT_NE(c.out.find("--set ..=1"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("empty part"), std::string::npos) << c.out;
  // An AOR box whose toe lies behind its back wall, refused when the case is read.
  write(file("box.toml"), two_bodies_case("[scene.aor]\nx_back = 0.05\nx_front = 0.0\n"
                                          "y_min = 0.0\ny_max = 0.04\n",
                                          "clump", "", "measure = \"I\"\n"));
  c = app("info --case " + file("box.toml"));
  EXPECT_EQ(c.rc, 2) << c.out;
  EXPECT_NE(c.out.find("scene.aor.x_front"), std::string::npos) << c.out;
}

}  // namespace
}  // namespace ss
