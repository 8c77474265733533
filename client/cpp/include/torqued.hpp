// torqued.hpp: the C++17 client of the torqued dynamics server, header-only, on top of the C
// client (torqued.h, libtorqued_client_c). RAII torqued::Client and torqued::Model; calls on
// spans of doubles (torqued::span: from a pointer and size, std::vector, std::array, std::span) and, when Eigen is found, on
// Eigen vectors and matrices. Each call throws torqued::Error (status, message, configuration,
// field) or, as try_*, returns the torqued_status without throwing, for real-time code.
//
// Sizes: a call's number of configurations n is q.size() / nq; every other array must have
// n · nv values (n · nv · nv for M, n · 6 · nv for a Jacobian), row-major per configuration.
// Units SI (rad, m, N·m, N, kg). Threads: a Client and its Models belong to the thread that
// opened the Client. Once a Model is open the calls allocate nothing of their own (one that
// throws allocates its message; the transport allocates one small block per request).
//
// ros2_control: the calculate_* members follow dynamics_interface::DynamicsInterface
// (calculate_inertia, calculate_coriolis, calculate_gravity, calculate_jacobian,
// calculate_link_transform), one configuration each, so that a plugin is a thin shim.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <type_traits>

#if !defined(TORQUED_NO_EIGEN) && __has_include(<Eigen/Core>)
#include <Eigen/Core>
#define TORQUED_HAS_EIGEN 1
#endif

#include "torqued.h"

namespace torqued {

namespace detail {
template <class C, class = void>
struct is_eigen : std::false_type {};
template <class C>
struct is_eigen<C, std::void_t<typename C::Scalar>> : std::true_type {};
}  // namespace detail

/// A view of contiguous values: from a pointer and a size, a C array, any container with
/// data() and size() (std::vector, std::array, std::span), but not an Eigen object (those
/// have overloads of their own).
template <class T>
class span {
   public:
    constexpr span() noexcept = default;
    constexpr span(T* data, std::size_t size) noexcept : data_(data), size_(size) {}
    template <std::size_t N>
    constexpr span(T (&array)[N]) noexcept : data_(array), size_(N) {}
    template <class Container, class = decltype(std::declval<Container&>().data()),
              class = std::enable_if_t<!detail::is_eigen<std::remove_cv_t<Container>>::value>>
    constexpr span(Container& c) noexcept : data_(c.data()), size_(c.size()) {}
    template <class Container, class = decltype(std::declval<const Container&>().data()),
              class = std::enable_if_t<!detail::is_eigen<Container>::value>, class = void>
    constexpr span(const Container& c) noexcept : data_(c.data()), size_(c.size()) {}
    constexpr T* data() const noexcept { return data_; }
    constexpr std::size_t size() const noexcept { return size_; }

   private:
    T* data_ = nullptr;
    std::size_t size_ = 0;
};

/// A failed call: its status, the library's message, and where the server named them the
/// configuration (-1 otherwise) and field ("" otherwise) at fault.
class Error : public std::runtime_error {
   public:
    Error(torqued_status status, std::string message, long long configuration = -1,
          std::string field = {})
        : std::runtime_error(std::string(torqued_status_name(status)) + ": " + message),
          status_(status),
          configuration_(configuration),
          field_(std::move(field)) {}
    torqued_status status() const noexcept { return status_; }
    long long configuration() const noexcept { return configuration_; }
    const std::string& field() const noexcept { return field_; }

   private:
    torqued_status status_;
    long long configuration_;
    std::string field_;
};

/// The frame of a Jacobian's rows (Pinocchio's ReferenceFrame).
enum class Reference {
    World = TORQUED_REFERENCE_WORLD,
    Local = TORQUED_REFERENCE_LOCAL,
    LocalWorldAligned = TORQUED_REFERENCE_LOCAL_WORLD_ALIGNED,
};

class Client;

/// One served model. Movable, not copyable; closed when destroyed.
class Model {
   public:
    Model(Model&& other) noexcept : m_(std::exchange(other.m_, nullptr)), scratch_(std::move(other.scratch_)) {}
    Model& operator=(Model&& other) noexcept {
        if (this != &other) {
            torqued_model_close(m_);
            m_ = std::exchange(other.m_, nullptr);
            scratch_ = std::move(other.scratch_);
        }
        return *this;
    }
    Model(const Model&) = delete;
    Model& operator=(const Model&) = delete;
    ~Model() { torqued_model_close(m_); }

    /// Degrees of freedom nv (length of q̇, q̈, τ).
    std::size_t dof() const noexcept { return torqued_model_dof(m_); }
    /// Length of q (nv + 1 with a free-flyer base).
    std::size_t nq() const noexcept { return torqued_model_nq(m_); }
    std::string name() const { return torqued_model_name(m_); }
    /// "fixed" or "free-flyer".
    std::string root_joint() const { return torqued_model_root_joint(m_); }
    /// Dof i's name (a free-flyer's base dofs first).
    std::string joint_name(std::size_t i) const {
        const char* name = torqued_model_joint_name(m_, i);
        if (!name) throw Error(TORQUED_BAD_ARGUMENT, "no dof " + std::to_string(i));
        return name;
    }
    /// The C handle, for calls this header does not wrap.
    torqued_model* handle() const noexcept { return m_; }

    // Returning the status (never throwing): for real-time loops.
    torqued_status try_rnea(span<const double> q, span<const double> qd, span<const double> qdd,
                            span<double> tau) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {qd.size(), qdd.size(), tau.size()}, dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_rnea(m_, n, q.data(), qd.data(), qdd.data(), tau.data());
    }
    torqued_status try_gravity(span<const double> q, span<double> tau) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {tau.size()}, dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_gravity(m_, n, q.data(), tau.data());
    }
    torqued_status try_mass_matrix(span<const double> q, span<double> mass) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {mass.size()}, dof() * dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_mass_matrix(m_, n, q.data(), mass.data());
    }
    torqued_status try_nle(span<const double> q, span<const double> qd, span<double> tau) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {qd.size(), tau.size()}, dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_nle(m_, n, q.data(), qd.data(), tau.data());
    }
    torqued_status try_forward(span<const double> q, span<const double> qd, span<const double> tau,
                               span<double> qdd) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {qd.size(), tau.size(), qdd.size()}, dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_forward(m_, n, q.data(), qd.data(), tau.data(), qdd.data());
    }
    torqued_status try_frame_placement(span<const double> q, const char* link, span<double> rotation,
                                       span<double> translation) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {rotation.size() / 9 * 9 == rotation.size() ? rotation.size() / 9 : 0,
                         translation.size() / 3 * 3 == translation.size() ? translation.size() / 3 : 0},
                  1))
            return TORQUED_BAD_ARGUMENT;
        return torqued_frame_placement(m_, n, q.data(), link, rotation.data(), translation.data());
    }
    torqued_status try_jacobian(span<const double> q, const char* link, Reference reference,
                                span<double> jacobian) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {jacobian.size()}, 6 * dof())) return TORQUED_BAD_ARGUMENT;
        return torqued_jacobian(m_, n, q.data(), link, static_cast<torqued_reference>(reference),
                                jacobian.data());
    }
    torqued_status try_com(span<const double> q, span<double> com, span<double> jacobian) noexcept {
        std::size_t n = count(q);
        if (!fits(n, q, {com.size() % 3 ? 0 : com.size() / 3,
                         jacobian.size() == 0 ? n : (jacobian.size() % (3 * dof()) ? 0 : jacobian.size() / (3 * dof()))},
                  1))
            return TORQUED_BAD_ARGUMENT;
        return torqued_com(m_, n, q.data(), com.data(), jacobian.size() ? jacobian.data() : nullptr);
    }

    // Throwing torqued::Error.
    void rnea(span<const double> q, span<const double> qd, span<const double> qdd, span<double> tau) {
        check(try_rnea(q, qd, qdd, tau), "rnea");
    }
    void gravity(span<const double> q, span<double> tau) { check(try_gravity(q, tau), "gravity"); }
    void mass_matrix(span<const double> q, span<double> mass) {
        check(try_mass_matrix(q, mass), "mass_matrix");
    }
    void nle(span<const double> q, span<const double> qd, span<double> tau) {
        check(try_nle(q, qd, tau), "nle");
    }
    void forward(span<const double> q, span<const double> qd, span<const double> tau, span<double> qdd) {
        check(try_forward(q, qd, tau, qdd), "forward");
    }
    void frame_placement(span<const double> q, const std::string& link, span<double> rotation,
                         span<double> translation) {
        check(try_frame_placement(q, link.c_str(), rotation, translation), "frame_placement");
    }
    void jacobian(span<const double> q, const std::string& link, Reference reference, span<double> j) {
        check(try_jacobian(q, link.c_str(), reference, j), "jacobian");
    }
    void com(span<const double> q, span<double> com, span<double> jacobian = {}) {
        check(try_com(q, com, jacobian), "com");
    }

    // ros2_control's dynamics_interface shapes (one configuration each).
    /// M(q), nv × nv row-major (symmetric).
    void calculate_inertia(span<const double> q, span<double> inertia) { mass_matrix(q, inertia); }
    /// C(q, q̇) q̇ (nle minus gravity).
    void calculate_coriolis(span<const double> q, span<const double> qd, span<double> coriolis) {
        nle(q, qd, coriolis);
        gravity(q, span<double>(scratch_.data(), dof()));
        for (std::size_t i = 0; i < dof(); i++) coriolis.data()[i] -= scratch_[i];
    }
    /// g(q).
    void calculate_gravity(span<const double> q, span<double> gravity_torques) {
        gravity(q, gravity_torques);
    }
    /// The 6 × nv Jacobian of `link` in world axes at the link's origin (row-major).
    void calculate_jacobian(span<const double> q, const std::string& link, span<double> j) {
        jacobian(q, link, Reference::LocalWorldAligned, j);
    }
    /// world_from_link as a 4 × 4 homogeneous transform, row-major.
    void calculate_link_transform(span<const double> q, const std::string& link, span<double> transform) {
        if (transform.size() != 16) throw Error(TORQUED_BAD_ARGUMENT, "a transform has 16 values");
        double rotation[9], translation[3];
        frame_placement(q, link, rotation, translation);
        double* t = transform.data();
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) t[4 * r + c] = rotation[3 * r + c];
            t[4 * r + 3] = translation[r];
        }
        t[12] = t[13] = t[14] = 0.0;
        t[15] = 1.0;
    }

#ifdef TORQUED_HAS_EIGEN
    using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    void gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> tau) {
        gravity(in(q), out(tau));
    }
    void rnea(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
              const Eigen::Ref<const Eigen::VectorXd>& qdd, Eigen::Ref<Eigen::VectorXd> tau) {
        rnea(in(q), in(qd), in(qdd), out(tau));
    }
    void nle(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
             Eigen::Ref<Eigen::VectorXd> tau) {
        nle(in(q), in(qd), out(tau));
    }
    void forward(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                 const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> qdd) {
        forward(in(q), in(qd), in(tau), out(qdd));
    }
    /// M(q) into an nv × nv matrix (M is symmetric: any storage order).
    void mass_matrix(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> mass) {
        if (mass.rows() != Eigen::Index(dof()) || mass.cols() != Eigen::Index(dof()) ||
            mass.outerStride() != mass.rows())
            throw Error(TORQUED_BAD_ARGUMENT, "M must be a contiguous nv × nv matrix");
        mass_matrix(in(q), span<double>(mass.data(), dof() * dof()));
    }
    /// The 6 × nv Jacobian of `link` in `reference` into a row-major matrix.
    void jacobian(const Eigen::Ref<const Eigen::VectorXd>& q, const std::string& link, Reference reference,
                  Eigen::Ref<RowMatrix> j) {
        if (j.rows() != 6 || j.cols() != Eigen::Index(dof()) || j.outerStride() != j.cols())
            throw Error(TORQUED_BAD_ARGUMENT, "J must be a contiguous row-major 6 × nv matrix");
        jacobian(in(q), link, reference, span<double>(j.data(), 6 * dof()));
    }
#endif

   private:
    friend class Client;
    explicit Model(torqued_model* m) : m_(m), scratch_(torqued_model_dof(m)) {}

    std::size_t count(span<const double> q) const noexcept {
        std::size_t n = nq();
        return n ? q.size() / n : 0;
    }
    bool fits(std::size_t n, span<const double> q, std::initializer_list<std::size_t> sizes,
              std::size_t per) const noexcept {
        bool ok = n != 0 && q.size() == n * nq();
        for (std::size_t s : sizes) ok = ok && s == n * per;
        size_error_ = !ok;
        return ok;
    }
    void check(torqued_status s, const char* call) const {
        if (s == TORQUED_OK) return;
        if (s == TORQUED_BAD_ARGUMENT && std::exchange(size_error_, false))
            throw Error(s, std::string(call) + ": array sizes do not fit n = q.size() / nq");
        throw Error(s, torqued_last_error(m_), torqued_last_error_configuration(m_),
                    torqued_last_error_field(m_));
    }
#ifdef TORQUED_HAS_EIGEN
    static span<const double> in(const Eigen::Ref<const Eigen::VectorXd>& v) {
        return span<const double>(v.data(), std::size_t(v.size()));
    }
    static span<double> out(Eigen::Ref<Eigen::VectorXd> v) {
        return span<double>(v.data(), std::size_t(v.size()));
    }
#endif

    torqued_model* m_;
    std::vector<double> scratch_;
    mutable bool size_error_ = false;
};

/// A connection to a torqued server. Movable, not copyable; closed when destroyed.
class Client {
   public:
    /// Connects to `instance` ("" : $TORQUED_INSTANCE or "torqued").
    explicit Client(const std::string& instance = "", torqued_options options = torqued_options_default()) {
        torqued_status s =
            torqued_client_open_with(instance.empty() ? nullptr : instance.c_str(), &options, &c_);
        if (s != TORQUED_OK) throw Error(s, torqued_last_error(nullptr));
    }
    Client(Client&& other) noexcept : c_(std::exchange(other.c_, nullptr)) {}
    Client& operator=(Client&& other) noexcept {
        if (this != &other) {
            torqued_client_close(c_);
            c_ = std::exchange(other.c_, nullptr);
        }
        return *this;
    }
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;
    ~Client() { torqued_client_close(c_); }

    /// Opens a served model (throws TORQUED_MODEL_NOT_FOUND with the served names).
    Model model(const std::string& name) {
        torqued_model* m = nullptr;
        torqued_status s = torqued_model_open(c_, name.c_str(), &m);
        if (s != TORQUED_OK) throw Error(s, torqued_last_error(nullptr));
        return Model(m);
    }
    /// How long every call waits for its answer before TORQUED_TIMEOUT.
    void set_timeout_ms(std::uint32_t ms) { torqued_client_set_timeout_ms(c_, ms); }
    torqued_client* handle() const noexcept { return c_; }

   private:
    torqued_client* c_ = nullptr;
};

}  // namespace torqued
