// `rigidsweep serve [MESH | SPEC.json | PART.step] [--port P]` (docs/SERVE.md): a local web page that drags
// handles of a planar mesh and inspects swept hex meshes. The server owns the solvers
// (serve_session.hpp); the page only draws. Bound to 127.0.0.1 only.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/error.hpp>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>
#ifdef RIGIDSWEEP_HAVE_GMSH
#include <rigidsweep/sweep/outline_mesher.hpp>
#endif

#include "cli_common.hpp"
#include "serve_assets.hpp"
#include "serve_session.hpp"
#include "subcommands.hpp"

// Last: it brings <resolv.h>, whose `_res` macro breaks Eigen's headers if they come after it.
#include <httplib.h>

namespace rigidsweep::cli {
namespace {

namespace fs = std::filesystem;
using serve::Json;

constexpr const char* loopback = "127.0.0.1";

struct ServeArgs {
  std::string input;
  int port = 8017;
  int drag_iterations = serve::DragSettings{}.max_iterations;
  double drag_budget_ms = serve::DragSettings{}.budget_seconds * 1e3;
  bool untangle = true;
};

/// A request the server refuses: HTTP status and the message the page shows.
struct ApiError {
  int status = 400;
  std::string message;
};

// ---- strict reading of request bodies ---------------------------------------------------------

class Body {
public:
  Body(const httplib::Request& req, std::initializer_list<const char*> allowed) {
    if (req.body.empty()) {
      j_ = Json::object();
    } else {
      try {
        j_ = Json::parse(req.body);
      } catch (const Json::exception& e) {  // syntax, bad UTF-8, a number out of range
        throw ApiError{400, fmt::format("the request body is not valid JSON: {}", e.what())};
      }
    }
    if (!j_.is_object()) throw ApiError{400, "the request body must be a JSON object"};
    for (const auto& [key, value] : j_.items()) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || key == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += fmt::format("{}'{}'", list.empty() ? "" : ", ", a);
        throw ApiError{400, fmt::format("unknown key '{}' (expected {})", key, list.empty() ? "none" : list)};
      }
    }
  }

  bool has(const char* key) const { return j_.contains(key); }

  std::string string(const char* key) const {
    const Json& v = get(key);
    if (!v.is_string()) throw ApiError{400, fmt::format("'{}' must be a string", key)};
    return v.get<std::string>();
  }

  std::vector<Index> indices(const char* key) const {
    const Json& v = get(key);
    if (!v.is_array()) throw ApiError{400, fmt::format("'{}' must be an array of vertex indices", key)};
    std::vector<Index> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Json& x = v[i];
      if (!x.is_number_integer())
        throw ApiError{400, fmt::format("'{}'[{}] must be an integer vertex index", key, i)};
      const auto n = x.get<std::int64_t>();
      if (n < 0 || n > std::numeric_limits<Index>::max())
        throw ApiError{400, fmt::format("'{}'[{}]: vertex {} is out of range", key, i, n)};
      out.push_back(static_cast<Index>(n));
    }
    return out;
  }

  std::vector<Vec2> points(const char* key) const {
    const Json& v = get(key);
    if (!v.is_array()) throw ApiError{400, fmt::format("'{}' must be an array of [x, y] pairs", key)};
    std::vector<Vec2> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const Json& p = v[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
        throw ApiError{400, fmt::format("'{}'[{}] must be a pair of numbers [x, y]", key, i)};
      const Vec2 q(p[0].get<double>(), p[1].get<double>());
      if (!q.allFinite()) throw ApiError{400, fmt::format("'{}'[{}] is not finite", key, i)};
      out.push_back(q);
    }
    return out;
  }

private:
  const Json& get(const char* key) const {
    if (!j_.contains(key)) throw ApiError{400, fmt::format("missing key '{}'", key)};
    return j_.at(key);
  }
  Json j_;
};

// ---- the server's state -------------------------------------------------------------------------

class ServeState {
public:
  explicit ServeState(const ServeArgs& a) {
    drag_.max_iterations = a.drag_iterations;
    drag_.budget_seconds = a.drag_budget_ms * 1e-3;
    untangle_ = a.untangle;
  }

  /// Opens a planar mesh, a sweep spec, or (onto the open mesh) a handle file. On failure the
  /// current session stays as it was.
  Json open(const std::string& path_text) {
    const fs::path path(path_text);
    std::error_code ec;
    if (path_text.empty()) throw ApiError{400, "'path' is empty"};
    if (!fs::exists(path, ec)) throw IoError(fmt::format("cannot open '{}': no such file", path_text));
    if (fs::is_directory(path, ec)) throw IoError(fmt::format("cannot open '{}': it is a folder", path_text));
    if (is_cad_file(path)) {
      CadSweepSpec spec;
      spec.file = path_text;
      return open_cad(std::move(spec), path_text);
    }
    if (path.extension() == ".json") {
      if (is_handle_file(path)) return open_handles(path);
      if (spec_names_geometry(read_text(path), path_text))
        return open_cad(read_cad_sweep_spec(path), path_text);
      SweepOptions options;
#ifdef RIGIDSWEEP_HAVE_GMSH
      options.outline_mesher = mesh_outline_quads;
#endif
      auto s = std::make_shared<serve::SweepSession>(path, options);
      Json j = s->json();
      sweep_ = std::move(s);
      close_cad();
      mode_ = "sweep";
      return {{"kind", "sweep"}, {"sweep", std::move(j)}};
    }
    auto s = std::make_unique<serve::DeformSession>(read_poly_mesh(path), path_text);
    s->drag_settings() = drag_;
    s->set_untangle(untangle_);
    Json j = s->mesh_json();
    deform_ = std::move(s);
    mode_ = "deform";
    return {{"kind", "mesh"}, {"mesh", std::move(j)}};
  }

  /// Sweeps the open CAD model (once) and makes its hex mesh the sweep view's.
  Json mesh_cad() {
#ifdef RIGIDSWEEP_HAVE_GMSH
    serve::CadSession& c = cad();
    c.mesh();
    sweep_ = c.mesh_view();
    mode_ = "sweep";
    return {{"kind", "sweep"}, {"sweep", sweep_->json()}};
#else
    cad();  // 409: there is none
    return {};
#endif
  }

  Json cad_json() {
#ifdef RIGIDSWEEP_HAVE_GMSH
    return cad().json();
#else
    cad();
    return {};
#endif
  }

  Json info() const {
    return {{"version", RIGIDSWEEP_VERSION},
            {"three", serve_has_three()},
            {"mode", mode_},
            {"has_mesh", deform_ != nullptr},
            {"has_sweep", sweep_ != nullptr},
            {"has_cad", has_cad()},
            {"gmsh", have_gmsh()},
            {"drag", {{"max_iterations", drag_.max_iterations}, {"budget_ms", drag_.budget_seconds * 1e3}}},
            {"methods", {"paper", "arap", "siiv", "igarashi", "affine", "laplace"}}};
  }

  serve::DeformSession& deform() {
    if (!deform_) throw ApiError{409, "no planar mesh is open: open one first"};
    return *deform_;
  }
  const serve::HexView& sweep() {
    if (!sweep_)
      throw ApiError{409, has_cad() ? "the CAD model is not meshed yet: press Mesh first"
                                    : "no sweep is open: open a sweep spec (.json) or a CAD file first"};
    return *sweep_;
  }

private:
  static constexpr bool have_gmsh() {
#ifdef RIGIDSWEEP_HAVE_GMSH
    return true;
#else
    return false;
#endif
  }

  static std::string read_text(const fs::path& path) {
    std::ifstream in(path);
    if (!in) throw IoError(fmt::format("cannot read '{}'", path.string()));
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

  /// Reads and classifies a CAD model (a file, or a spec with "geometry") and triangulates its
  /// faces for the page. Without the Gmsh module: a clear error, the session unchanged.
  Json open_cad(CadSweepSpec spec, const std::string& name) {
#ifdef RIGIDSWEEP_HAVE_GMSH
    // Stop a long sweep when the server is asked to stop (Ctrl-C, SIGTERM).
    spec.deform.on_iteration = [](const IterationInfo&) { return !interrupt_requested(); };
    spec.untangle.should_continue = [](const UntangleProgress&) { return !interrupt_requested(); };
    auto c = std::make_unique<serve::CadSession>(std::move(spec), name);
    Json j = c->json();
    cad_ = std::move(c);
    sweep_.reset();  // the sweep view shows this model's mesh once it is meshed
    mode_ = "cad";
    return {{"kind", "cad"}, {"cad", std::move(j)}};
#else
    throw InvalidInputError(fmt::format(
        "{}: opening a CAD model (.step .stp .iges .igs .brep, or a spec with \"geometry\") needs the Gmsh "
        "module, and this build of rigidsweep has none (rebuild with the Gmsh SDK, RIGIDSWEEP_WITH_GMSH)",
        spec.file.empty() ? name : spec.file));
#endif
  }

  bool has_cad() const {
#ifdef RIGIDSWEEP_HAVE_GMSH
    return cad_ != nullptr;
#else
    return false;
#endif
  }

  void close_cad() {
#ifdef RIGIDSWEEP_HAVE_GMSH
    cad_.reset();
#endif
  }

#ifdef RIGIDSWEEP_HAVE_GMSH
  serve::CadSession& cad() {
    if (!cad_)
      throw ApiError{409, "no CAD model is open: open a .step, .stp, .iges, .igs or .brep file first"};
    return *cad_;
  }
#else
  [[noreturn]] static void cad() {
    throw ApiError{409, "no CAD model is open (this build has no Gmsh module to read one)"};
  }
#endif

  static bool is_handle_file(const fs::path& path) {
    std::ifstream in(path);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Comments are allowed in both kinds of file; a top-level "handles" key is the handle file's.
    const Json j = Json::parse(text, nullptr, false, true);
    return j.is_object() && j.contains("handles");
  }

  Json open_handles(const fs::path& path) {
    serve::DeformSession& s = deform();
    const HandleFile h = read_handle_file(path, s.rest(), s.options());
    std::vector<Index> vertices;
    std::vector<Vec2> targets;
    for (const Handle& x : h.handles) vertices.push_back(x.vertex), targets.push_back(x.position);
    const DeformOptions old = s.options();
    s.set_options(h.options);
    try {
      s.set_handles(vertices, targets);
    } catch (...) {
      s.set_options(old);
      throw;
    }
    return {{"kind", "handles"}, {"state", s.state_json()}};
  }

  serve::DragSettings drag_;
  bool untangle_ = true;
  std::unique_ptr<serve::DeformSession> deform_;
  std::shared_ptr<const serve::HexView> sweep_;
#ifdef RIGIDSWEEP_HAVE_GMSH
  std::unique_ptr<serve::CadSession> cad_;
#endif
  std::string mode_ = "none";
};

int status_of(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::invalid_input:
    case ErrorKind::io:
      return 400;
    case ErrorKind::no_valid_result:
      return 422;
    case ErrorKind::internal:
      break;
  }
  return 500;
}

void reply(httplib::Response& res, int status, const Json& j) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  // Messages may quote what the client sent: never fail on bytes that are not UTF-8.
  res.set_content(j.dump(-1, ' ', false, Json::error_handler_t::replace), "application/json");
}

void reply_error(httplib::Response& res, int status, const std::string& message, std::string_view kind) {
  reply(res, status, Json{{"error", message}, {"kind", kind}});
}

/// Runs one API handler under the state's lock, turning every exception into a JSON error.
template <class F>
httplib::Server::Handler api(std::mutex& m, F f) {
  return [&m, f](const httplib::Request& req, httplib::Response& res) {
    try {
      const std::lock_guard lock(m);
      auto answer = f(req);
      if constexpr (std::is_same_v<decltype(answer), std::string>) {  // JSON text already
        res.status = 200;
        res.set_header("Cache-Control", "no-store");
        res.set_content(std::move(answer), "application/json");
      } else {
        reply(res, 200, answer);
      }
    } catch (const ApiError& e) {
      reply_error(res, e.status, e.message, "request");
    } catch (const Error& e) {
      const int status = status_of(e.kind());
      reply_error(res, status, e.what(),
                  e.kind() == ErrorKind::invalid_input     ? "invalid_input"
                  : e.kind() == ErrorKind::no_valid_result ? "no_valid_result"
                  : e.kind() == ErrorKind::io              ? "io"
                                                           : "internal");
    } catch (const std::bad_alloc&) {
      reply_error(res, 500, "out of memory", "internal");
    } catch (const std::exception& e) {
      reply_error(res, 500, e.what(), "internal");
    } catch (...) {
      reply_error(res, 500, "unknown exception", "internal");
    }
  };
}

void add_routes(httplib::Server& server, ServeState& state, std::mutex& m) {
  for (const ServeAsset& a : serve_assets()) {
    const std::string body(a.data, a.size);
    const std::string mime = std::string(a.mime) + "; charset=utf-8";
    server.Get(a.url, [body, mime](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-cache");
      res.set_content(body, mime.c_str());
    });
  }

  server.Get("/api/info", api(m, [&](const httplib::Request&) { return state.info(); }));
  server.Post("/api/open", api(m, [&](const httplib::Request& req) {
                const Body b(req, {"path"});
                return state.open(b.string("path"));
              }));
  server.Get("/api/mesh", api(m, [&](const httplib::Request&) { return state.deform().mesh_json(); }));
  server.Get("/api/sweep", api(m, [&](const httplib::Request&) { return state.sweep().json(); }));
  server.Get("/api/cad", api(m, [&](const httplib::Request&) { return state.cad_json(); }));
  server.Post("/api/cad/mesh", api(m, [&](const httplib::Request& req) {
                const Body b(req, {});
                return state.mesh_cad();
              }));
  server.Get("/api/state", api(m, [&](const httplib::Request&) { return state.deform().state_json(); }));

  server.Post("/api/handles", api(m, [&](const httplib::Request& req) {
                const Body b(req, {"vertices", "targets"});
                serve::DeformSession& s = state.deform();
                std::optional<std::vector<Vec2>> targets;
                if (b.has("targets")) targets = b.points("targets");
                const std::vector<Index> v = b.indices("vertices");
                for (std::size_t i = 0; i < v.size(); ++i)
                  if (v[i] >= s.rest().n_vertices())
                    throw ApiError{400,
                                   fmt::format("'vertices'[{}]: vertex {} is out of range (the mesh has {} "
                                               "vertices)",
                                               i, v[i], s.rest().n_vertices())};
                s.set_handles(v, targets);
                return s.state_json();
              }));
  // A drag update (bounded, warm-started) or the release (to convergence).
  auto solve = [&](bool drag) {
    return api(m, [&state, drag](const httplib::Request& req) {
      const auto start = std::chrono::steady_clock::now();
      const Body b(req, {"targets"});
      serve::DeformSession& s = state.deform();
      std::vector<Vec2> targets = b.has("targets") ? b.points("targets") : s.targets();
      if (targets.size() != s.handles().size())
        throw ApiError{
            400, fmt::format("'targets' has {} points for {} handles", targets.size(), s.handles().size())};
      if (drag)
        s.drag(std::move(targets));
      else
        s.settle(std::move(targets));
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      return s.state_text(Json{{"server_ms", ms}});
    });
  };
  server.Post("/api/drag", solve(true));
  server.Post("/api/settle", solve(false));
  server.Post("/api/options", api(m, [&](const httplib::Request& req) {
                // Any option of deform_option_table(), read as a handle file's "options" object.
                serve::DeformSession& s = state.deform();
                s.set_options(deform_options_from_json(req.body.empty() ? std::string_view("{}") : req.body,
                                                       "the request body", s.options()));
                if (!s.handles().empty()) s.settle();
                return s.state_json();
              }));
  server.Post("/api/save", api(m, [&](const httplib::Request& req) {
                const Body b(req, {"mesh", "handles"});
                serve::DeformSession& s = state.deform();
                const fs::path mesh = b.has("mesh") ? fs::path(b.string("mesh")) : fs::path();
                const fs::path handles = b.has("handles") ? fs::path(b.string("handles")) : fs::path();
                if (mesh.empty() && handles.empty())
                  throw ApiError{400, "give 'mesh' and/or 'handles' to save"};
                if (!mesh.empty()) {
                  const MeshFormat f = format_from_path(mesh);
                  if (f == MeshFormat::svg || f == MeshFormat::inp || f == MeshFormat::exo)
                    throw ApiError{400,
                                   fmt::format("cannot write a planar mesh to '{}': use .obj, .off, .msh, "
                                               ".vtk or .vtu",
                                               mesh.string())};
                  check_output_path(mesh, "mesh");
                }
                if (!handles.empty()) check_output_path(handles, "handle file");
                s.save(mesh, handles);
                Json written = Json::array();
                if (!mesh.empty()) written.push_back(mesh.string());
                if (!handles.empty()) written.push_back(handles.string());
                return Json{{"written", written}};
              }));
  server.Get("/api/handles.json", [&](const httplib::Request&, httplib::Response& res) {
    try {
      const std::lock_guard lock(m);
      res.set_header("Content-Disposition", "attachment; filename=\"handles.json\"");
      res.set_content(state.deform().handle_file_json(), "application/json");
    } catch (const ApiError& e) {
      reply_error(res, e.status, e.message, "request");
    } catch (const std::exception& e) {
      reply_error(res, 500, e.what(), "internal");
    }
  });
}

void run_serve(const ServeArgs& a) {
  if (a.port < 0 || a.port > 65535) throw CliError(fmt::format("--port must be in 0..65535, got {}", a.port));
  if (a.drag_iterations < 1) throw CliError("--drag-iterations must be at least 1");
  if (!(a.drag_budget_ms > 0)) throw CliError("--drag-budget must be positive");

  ServeState state(a);
  std::mutex m;
  if (!a.input.empty()) state.open(a.input);  // a bad input file fails here, with its exit code

  httplib::Server server;
  server.set_payload_max_length(std::size_t{256} << 20);
  // A page on another site may not drive this server through the browser (DNS rebinding): only
  // requests addressed to the loopback host are served.
  int port = 0;
  server.set_pre_routing_handler([&port](const httplib::Request& req, httplib::Response& res) {
    const std::string host = req.get_header_value("Host");
    if (host == fmt::format("127.0.0.1:{}", port) || host == fmt::format("localhost:{}", port))
      return httplib::Server::HandlerResponse::Unhandled;
    reply_error(res, 403, fmt::format("requests must be addressed to 127.0.0.1:{}", port), "request");
    return httplib::Server::HandlerResponse::Handled;
  });
  server.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    reply_error(res, 500, "internal error", "internal");
  });
  server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (res.body.empty()) {
      reply_error(res, res.status,
                  res.status == 404 ? fmt::format("no such resource: {} {}", req.method, req.path)
                                    : fmt::format("HTTP {}", res.status),
                  "request");
    }
  });
  add_routes(server, state, m);

  if (a.port == 0) {
    port = server.bind_to_any_port(loopback);
    if (port < 0) throw IoError("cannot bind a port on 127.0.0.1");
  } else {
    if (!server.bind_to_port(loopback, a.port))
      throw IoError(fmt::format("cannot bind 127.0.0.1:{} (in use? try --port 0 for a free one)", a.port));
    port = a.port;
  }
  fmt::print("rigidsweep serve: http://127.0.0.1:{}/\n", port);
  std::fflush(stdout);

  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done.load()) {
      if (interrupt_requested()) {
        server.stop();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  const bool ok = server.listen_after_bind();
  done.store(true);
  watcher.join();
  if (!ok && !interrupt_requested()) throw IoError("the server stopped unexpectedly");
  std::fflush(stdout);
}

}  // namespace

void add_serve_command(CLI::App& app) {
  auto args = std::make_shared<ServeArgs>();
  CLI::App* sub = app.add_subcommand(
      "serve",
      "Serve a local web page (127.0.0.1) to drag handles of a planar mesh and inspect swept hex meshes.");
  sub->footer(
      "\nOpen the printed URL in a browser. INPUT is a planar mesh (.obj .off .msh .vtk .vtu), a sweep spec\n"
      "(.json) or a CAD model (.step .stp .iges .igs .brep, or a spec with \"geometry\"; needs the Gmsh\n"
      "module); others can be opened from the page. Stop with Ctrl-C. See docs/SERVE.md.\n"
      "Example: rigidsweep serve examples/figure.msh --port 8017");
  sub->add_option("INPUT", args->input, "Planar mesh, sweep spec or CAD model to open first")
      ->type_name("FILE");
  sub->add_option("--port", args->port, "Port on 127.0.0.1 (0: a free one, printed on stdout)")
      ->capture_default_str();
  sub->add_option("--drag-iterations", args->drag_iterations, "Most iterations per drag update")
      ->capture_default_str();
  sub->add_option("--drag-budget", args->drag_budget_ms, "Time budget of a drag update's iterations, ms")
      ->capture_default_str();
  sub->add_flag("--untangle,!--no-untangle", args->untangle,
                "Untangle a settled result's inverted elements with the handles held in place (default on)");
  sub->callback([args] { run_serve(*args); });
}

}  // namespace rigidsweep::cli
