// Integration tests of `h5tool` (pipeline/src/h5tool.cpp): exit codes (0 / 2 bad input / 4 output not written),
// one-line messages naming the file and the dataset or option, and atomic outputs (a failed export leaves no output
// file, no temporary file, and an existing output untouched). Inputs are synthetic packings in the simulator's
// layout (tests/analysis/synthetic.cpp), edited with the HDF5 C API to make each defect.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "synthetic.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int rc;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `h5tool ARGS` through the shell; `prefix` goes before it (e.g. "ulimit -f 1; "), `stdout_to` receives stdout.
Run h5tool(const std::string& args, const std::string& prefix = "", const std::string& stdout_to = "") {
  const auto base = synth::temp_path("h5tool_run");
  const std::string out = stdout_to.empty() ? base + ".out" : stdout_to;
  const std::string cmd = prefix + "exec '" SILBERT_H5TOOL_EXE "' " + args + " >'" + out + "' 2>'" + base + ".err'";
  const int st = std::system(("bash -c \"" + cmd + "\"").c_str());
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, stdout_to.empty() ? slurp(out) : "", slurp(base + ".err")};
}

std::string q(const std::string& s) { return "'" + s + "'"; }
int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }
bool has(const std::string& s, const std::string& w) { return s.find(w) != std::string::npos; }

// Names in the directory of `out` that start with its file name (the output itself or a temporary of it).
std::vector<std::string> leftovers(const fs::path& out) {
  std::vector<std::string> r;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    if (e.path().filename().string().rfind(out.filename().string(), 0) == 0) r.push_back(e.path().string());
  return r;
}

// Opens the file read-write and applies `edit` to it.
void edit(const std::string& path, const std::function<void(hid_t)>& fn) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0) << path;
  fn(f);
  H5Fclose(f);
}

void remove_ds(hid_t f, const char* ds) { ASSERT_GE(H5Ldelete(f, ds, H5P_DEFAULT), 0) << ds; }

// Creates dataset `ds` of shape `dims` (zeros) with file type `type`.
void add_ds(hid_t f, const char* ds, std::vector<hsize_t> dims, hid_t type = H5T_IEEE_F64LE) {
  hsize_t n = 1;
  for (auto d : dims) n *= d;
  std::vector<double> v(n, 0.0);
  const hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, ds, type, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << ds;
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  H5Dclose(d);
  H5Sclose(sp);
}

// Replaces dataset `ds` by doubles of shape `dims` (zeros).
void replace_ds(hid_t f, const char* ds, std::vector<hsize_t> dims) {
  remove_ds(f, ds);
  add_ds(f, ds, std::move(dims));
}

// A small packing (2 frames, 640 grains, 32 bed spheres) in the simulator's layout.
std::string packing(const std::string& stem) {
  const synth::Spec s = synth::small_fcc();
  const auto p = synth::temp_path(stem) + ".h5";
  synth::write(p, s);
  // synthetic.cpp writes only /observables/kinetic_energy; settle writes these too (README "Output layout")
  edit(p, [](hid_t f) {
    for (const char* g : {"/observables/contacts", "/observables/max_overlap"})
      H5Gclose(H5Gcreate2(f, g, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    add_ds(f, "/observables/contacts/value", {2}, H5T_STD_I64LE);
    add_ds(f, "/observables/max_overlap/value", {2});
  });
  return p;
}

// Expects exit `rc`, one line on stderr starting "h5tool: " that contains every word, and no file at `out`.
void expect_refused(const Run& r, int rc, const std::vector<std::string>& words, const fs::path& out = {}) {
  EXPECT_EQ(r.rc, rc) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("h5tool: ", 0), 0u) << r.err;
  for (const auto& w : words) EXPECT_TRUE(has(r.err, w)) << "'" << w << "' not in: " << r.err;
  if (!out.empty()) {
    const auto left = leftovers(out);
    EXPECT_TRUE(left.empty()) << left.front();
  }
}

}  // namespace

TEST(H5toolCli, ExportsAndInfoSucceed) {
  const auto in = packing("ok");
  const fs::path dir = synth::temp_path("ok_out");
  fs::create_directories(dir);
  auto r = h5tool("lammps " + q(in) + " -o " + q(dir / "last.dump"));
  ASSERT_EQ(r.rc, 0) << r.err;
  r = h5tool("lammps " + q(in) + " -o " + q(dir / "all.dump") + " --frames all");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto last = slurp(dir / "last.dump"), all = slurp(dir / "all.dump");
  EXPECT_EQ(lines(last), 9 + 672);
  EXPECT_EQ(lines(all), 2 * (9 + 672));
  EXPECT_EQ(all.substr(all.size() - last.size()), last) << "the last frame of --frames all is --frames last";
  EXPECT_TRUE(has(last, "ITEM: ATOMS id type x y z vx vy vz radius\n1 1 "));
  EXPECT_TRUE(has(last, "\n672 2 "));
  r = h5tool("xdmf " + q(in) + " -o " + q(dir / "v.xdmf"));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(has(slurp(dir / "v.xdmf"), ":/particles/bed/diameter</DataItem>"));
  r = h5tool("info " + q(in));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(has(r.out, "\"n_grains\":640")) << r.out;
  EXPECT_TRUE(has(r.out, "\"n_bed\":32")) << r.out;
  r = h5tool("observables " + q(in));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(lines(r.out), 3) << r.out;
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(has(e.path().string(), ".tmp.")) << e.path();
}

// The XDMF names the HDF5 relative to the XDMF's own directory, so that a reader finds it from anywhere.
TEST(H5toolCli, XdmfRefersToTheInputRelativeToItself) {
  const auto in = packing("rel");
  const fs::path dir = synth::temp_path("rel_sub");
  fs::create_directories(dir);
  ASSERT_EQ(h5tool("xdmf " + q(in) + " -o " + q(dir / "v.xdmf")).rc, 0);
  const auto x = slurp(dir / "v.xdmf");
  const auto a = x.find("Format=\"HDF\">") + 13, b = x.find(":/particles/grains/position/value", a);
  ASSERT_NE(b, std::string::npos) << x;
  EXPECT_TRUE(fs::equivalent(dir / x.substr(a, b - a), in)) << x.substr(a, b - a);
}

// H1: an input that fails half-way (velocities for fewer frames than positions) leaves no partial file, and an
// existing output is kept as it was.
TEST(H5toolCli, FailedExportLeavesNoFileAndKeepsTheExistingOne) {
  const auto in = packing("velshort");
  edit(in, [](hid_t f) { replace_ds(f, "/particles/grains/velocity/value", {1, 640, 3}); });
  const fs::path dir = synth::temp_path("velshort_out");
  fs::create_directories(dir);
  const auto out = dir / "out.dump";
  expect_refused(h5tool("lammps " + q(in) + " -o " + q(out) + " --frames all"), 2,
                 {in, "/particles/grains/velocity/value", "[1][640][3]", "[2][640][3]"}, out);
  std::ofstream(out) << "previous export\n";
  expect_refused(h5tool("lammps " + q(in) + " -o " + q(out) + " --frames all"), 2, {in});
  EXPECT_EQ(slurp(out), "previous export\n");
  EXPECT_EQ(leftovers(out).size(), 1u);
  expect_refused(h5tool("xdmf " + q(in) + " -o " + q(out)), 2, {in});
  EXPECT_EQ(slurp(out), "previous export\n");
}

// H3, H4, H5: a dataset of the layout that an exporter uses is missing.
TEST(H5toolCli, MissingDatasetIsExitTwoNamingFileAndDataset) {
  const std::vector<std::pair<std::string, const char*>> cases{{"lammps", "/particles/grains/velocity/value"},
                                                               {"lammps", "/particles/bed/position"},
                                                               {"lammps", "/particles/bed/diameter"},
                                                               {"xdmf", "/particles/grains/diameter"},
                                                               {"xdmf", "/particles/grains/box/edges"},
                                                               {"xdmf", "/particles/grains/velocity/value"},
                                                               {"xdmf", "/particles/bed/position"}};
  for (const auto& [cmd, ds] : cases) {
    const auto in = packing("missing");
    edit(in, [ds = ds](hid_t f) { remove_ds(f, ds); });
    const fs::path out = synth::temp_path("missing_out");
    SCOPED_TRACE(cmd + " without " + ds);
    expect_refused(h5tool(cmd + " " + q(in) + " -o " + q(out)), 2, {in, "missing dataset", ds}, out);
  }
  const auto in = packing("missing_obs");
  edit(in, [](hid_t f) { remove_ds(f, "/observables/max_overlap/value"); });
  expect_refused(h5tool("observables " + q(in)), 2, {in, "/observables/max_overlap/value"});
}

// H6: datasets whose sizes disagree with the positions' [F][N][3].
TEST(H5toolCli, ShapeMismatchNamesExpectedAndFound) {
  const std::vector<std::tuple<const char*, std::vector<hsize_t>, std::string, std::string>> cases{
      {"/particles/grains/diameter", {300}, "[300]", "[640]"},
      {"/particles/grains/position/time", {3}, "[3]", "[2]"},
      {"/particles/grains/box/edges", {2}, "[2]", "[3]"},
      {"/particles/bed/diameter", {31}, "[31]", "[32]"}};
  for (const auto& [ds, dims, found, expected] : cases) {
    for (const char* cmd : {"lammps", "xdmf"}) {
      const auto in = packing("shape");
      edit(in, [ds = ds, dims = dims](hid_t f) { replace_ds(f, ds, dims); });
      const fs::path out = synth::temp_path("shape_out");
      SCOPED_TRACE(std::string(cmd) + " " + ds);
      expect_refused(h5tool(std::string(cmd) + " " + q(in) + " -o " + q(out)), 2, {in, ds, found, expected}, out);
    }
  }
}

// H7: bad command lines name the bad value or option and what is accepted.
TEST(H5toolCli, BadOptionsNameTheValueAndTheAccepted) {
  const auto in = packing("opts");
  const fs::path out = synth::temp_path("opts_out");
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"lammps " + q(in) + " -o " + q(out) + " --frames 3", {"--frames '3'", "last, all"}},
      {"lammps " + q(in) + " -o " + q(out) + " --frames", {"--frames", "needs a value"}},
      {"lammps " + q(in) + " -o", {"-o", "needs a value"}},
      {"lammps " + q(in), {"missing -o"}},
      {"lammps " + q(in) + " -o " + q(out) + " --bogus", {"'--bogus'", "--frames last|all"}},
      {"xdmf " + q(in) + " -o " + q(out) + " --frames all", {"'--frames'", "accepted: -o"}},
      {"lammps " + q(in) + " extra.h5 -o " + q(out), {"'extra.h5'", "one input file"}},
      {"export " + q(in), {"'export'", "info, observables, lammps, xdmf"}},
      {"", {"missing subcommand", "info, observables, lammps, xdmf"}},
      {"info", {"missing input file"}}};
  for (const auto& [args, words] : cases) {
    SCOPED_TRACE(args);
    expect_refused(h5tool(args), 2, words, out);
  }
}

// H8: the input file itself is missing, not HDF5, truncated, of another schema, or the output would replace it.
TEST(H5toolCli, BadInputFileIsExitTwo) {
  const auto good = packing("good");
  const auto junk = synth::temp_path("junk") + ".h5";
  std::ofstream(junk) << "not an HDF5 file\n";
  const auto trunc = synth::temp_path("trunc") + ".h5";
  const auto bytes = slurp(good);
  std::ofstream(trunc, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const auto nope = synth::temp_path("nope") + ".h5";
  const auto noschema = packing("noschema");
  edit(noschema, [](hid_t f) { ASSERT_GE(H5Adelete_by_name(f, "/parameters", "schema", H5P_DEFAULT), 0); });
  const std::vector<std::pair<std::string, std::string>> cases{
      {nope, "no such file"}, {junk, "not an HDF5 file"}, {trunc, "truncated"}, {noschema, "schema"}};
  for (const auto& [file, word] : cases) {
    for (const char* cmd : {"info", "observables", "lammps", "xdmf"}) {
      const fs::path out = synth::temp_path("badfile_out");
      const std::string c = cmd;
      SCOPED_TRACE(c + " " + file);
      const auto r = h5tool(c + " " + q(file) + (c == "lammps" || c == "xdmf" ? " -o " + q(out) : ""));
      expect_refused(r, 2, {file, word}, out);
    }
  }
  const auto before = slurp(good);
  expect_refused(h5tool("lammps " + q(good) + " -o " + q(good)), 2, {"is the input file"});
  EXPECT_EQ(slurp(good), before);
}

// H2, H9: a write that fails (file size limit, full device) is exit 4 with one line, and leaves nothing behind.
TEST(H5toolCli, FailedWriteIsExitFour) {
  const auto in = packing("wfail");
  const fs::path dir = synth::temp_path("wfail_out");
  fs::create_directories(dir);
  // 1 KiB limit (the dump is ~100 kB, the XDMF ~3.5 kB), SIGXFSZ at its default: h5tool ignores it and sees EFBIG.
  for (const std::string& args : std::vector<std::string>{"lammps " + q(in) + " --frames all", "xdmf " + q(in)}) {
    const auto out = dir / "out";
    SCOPED_TRACE(args);
    expect_refused(h5tool(args + " -o " + q(out), "ulimit -f 1; "), 4, {out.string(), "File too large"}, out);
    std::ofstream(out) << "previous export\n";
    expect_refused(h5tool(args + " -o " + q(out), "ulimit -f 1; "), 4, {out.string()});
    EXPECT_EQ(slurp(out), "previous export\n");
    EXPECT_EQ(leftovers(out).size(), 1u);
    fs::remove(out);
  }
  if (!fs::is_character_file("/dev/full")) GTEST_SKIP() << "no /dev/full";
  for (const char* cmd : {"info", "observables"}) {
    SCOPED_TRACE(cmd);
    expect_refused(h5tool(std::string(cmd) + " " + q(in), "", "/dev/full"), 4, {"standard output"});
  }
}

// An output path that exists and is not a regular file is never replaced: exit 4, one line, left as it was.
TEST(H5toolCli, OutputThatIsNotARegularFileIsRefused) {
  const auto in = packing("notreg");
  const fs::path dir = synth::temp_path("notreg_out");
  fs::create_directories(dir / "out.dump");
  std::ofstream(dir / "out.dump" / "keep") << "x";
  for (const char* cmd : {"lammps", "xdmf"}) {
    SCOPED_TRACE(cmd);
    expect_refused(h5tool(std::string(cmd) + " " + q(in) + " -o " + q(dir / "out.dump")), 4,
                   {(dir / "out.dump").string(), "is a directory"});
    EXPECT_TRUE(fs::is_directory(dir / "out.dump"));
    EXPECT_EQ(slurp(dir / "out.dump" / "keep"), "x");
  }
  std::ofstream(dir / "target") << "target\n";
  fs::create_symlink(dir / "target", dir / "link");
  expect_refused(h5tool("lammps " + q(in) + " -o " + q(dir / "link")), 4, {"symbolic link"});
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_EQ(slurp(dir / "target"), "target\n");
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_FALSE(has(e.path().string(), ".tmp.")) << e.path();
  // A missing output directory is an I/O error too.
  expect_refused(h5tool("lammps " + q(in) + " -o " + q(dir / "nodir" / "out.dump")), 4,
                 {(dir / "nodir" / "out.dump").string(), "No such file or directory"});
}
