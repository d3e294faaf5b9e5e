#pragma once
/// \file
/// \brief The library's handle on the user's MPI communicator: a private duplicate, every call
/// checked, the exchanges the decomposed run needs, and a guard that turns one rank's failure
/// into a stop of every rank.
///
/// Needs MPI (the `bedload::mpi` CMake target, option BEDLOAD_MPI). MPI itself is initialised and
/// finalised by the user's program; the library only duplicates the communicator it is given, so
/// its messages never match the user's.

#include <mpi.h>

#include <algorithm>
#include <bedload/core/error.hpp>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace bedload::mpi {

/// \brief An MPI call failed; the message names the call and MPI's own text.
class CommunicationError : public Error {
 public:
  using Error::Error;
};

namespace detail {

inline void check(int code, const char* call) {
  if (code == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  throw CommunicationError(std::string("bedload: ") + call +
                           " failed: " + std::string(text, static_cast<std::size_t>(length)));
}

// Counts as MPI's int, refusing a message past 2^31 − 1 elements rather than truncating it.
inline int element_count(std::size_t elements) {
  if (elements > static_cast<std::size_t>(INT32_MAX)) {
    throw CommunicationError("bedload: a message of " + std::to_string(elements) +
                             " elements, more than MPI's int count allows");
  }
  return static_cast<int>(elements);
}

// Where each rank's part of \p counts elements starts when they are laid one after the other;
// \p total receives the sum.
inline std::vector<int> offsets_of(const std::vector<int>& counts, std::size_t& total) {
  std::vector<int> at(counts.size(), 0);
  total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    at[r] = element_count(total);
    total += static_cast<std::size_t>(counts[r]);
  }
  return at;
}

// An MPI datatype of sizeof(T) contiguous bytes, so that the counts are in elements of T and
// a message of records may pass 2 GiB (a gathered checkpoint of 10^8 grains, say).
template <class T>
class ElementType {
 public:
  ElementType() {
    check(MPI_Type_contiguous(static_cast<int>(sizeof(T)), MPI_BYTE, &m_type),
          "MPI_Type_contiguous");
    check(MPI_Type_commit(&m_type), "MPI_Type_commit");
  }
  ~ElementType() { MPI_Type_free(&m_type); }
  ElementType(const ElementType&) = delete;
  ElementType& operator=(const ElementType&) = delete;
  [[nodiscard]] MPI_Datatype get() const noexcept { return m_type; }

 private:
  MPI_Datatype m_type = MPI_DATATYPE_NULL;
};

}  // namespace detail

/// \brief A duplicate of the user's communicator, with errors returned (and thrown as
/// CommunicationError) instead of MPI's default abort, and the typed exchanges of the decomposed
/// run. Values travel as bytes, so any trivially copyable type goes.
class Communicator {
 public:
  /// \brief Duplicate \p comm (MPI must be initialised).
  explicit Communicator(MPI_Comm comm = MPI_COMM_WORLD) {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (initialised == 0) {
      throw CommunicationError(
          "bedload: MPI is not initialised: call MPI_Init before building a Communicator");
    }
    detail::check(MPI_Comm_dup(comm, &m_comm), "MPI_Comm_dup");
    detail::check(MPI_Comm_set_errhandler(m_comm, MPI_ERRORS_RETURN), "MPI_Comm_set_errhandler");
    detail::check(MPI_Comm_rank(m_comm, &m_rank), "MPI_Comm_rank");
    detail::check(MPI_Comm_size(m_comm, &m_size), "MPI_Comm_size");
  }
  /// \brief Another duplicate of \p other's communicator (collective over it).
  Communicator(const Communicator& other) : Communicator(other.m_comm) {}
  /// \brief Take another duplicate of \p other's communicator (collective over it).
  Communicator& operator=(const Communicator& other) {
    if (this != &other) {
      Communicator copy(other);
      swap(copy);
    }
    return *this;
  }
  /// \brief Take \p other's duplicate (\p other is left without one).
  Communicator(Communicator&& other) noexcept
      : m_comm(std::exchange(other.m_comm, MPI_COMM_NULL)),
        m_rank(other.m_rank),
        m_size(other.m_size) {}
  /// \brief Exchange the duplicates of this and \p other.
  Communicator& operator=(Communicator&& other) noexcept {
    swap(other);
    return *this;
  }
  ~Communicator() {
    int finalised = 1;
    MPI_Finalized(&finalised);
    if (m_comm != MPI_COMM_NULL && finalised == 0) MPI_Comm_free(&m_comm);
  }

  /// \brief This process's rank.
  [[nodiscard]] int rank() const noexcept { return m_rank; }
  /// \brief Number of ranks.
  [[nodiscard]] int size() const noexcept { return m_size; }
  /// \brief The duplicate communicator.
  [[nodiscard]] MPI_Comm get() const noexcept { return m_comm; }

  /// \brief Whether \p flag holds on any rank (a logical or: exact, so its order is immaterial).
  [[nodiscard]] bool any(bool flag) const {
    int in = flag ? 1 : 0;
    int out = 0;
    detail::check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, m_comm), "MPI_Allreduce");
    return out != 0;
  }
  /// \brief The largest \p value over the ranks (exact in any order).
  [[nodiscard]] double max(double value) const {
    double out = 0.0;
    detail::check(MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MAX, m_comm), "MPI_Allreduce");
    return out;
  }
  /// \brief The smallest \p value over the ranks (exact in any order).
  [[nodiscard]] double min(double value) const { return -max(-value); }
  /// \brief The sum of the integers \p values, element-wise, on every rank (integer addition is
  /// exact, so the order MPI takes does not change the result).
  void sum_integers(std::vector<std::int64_t>& values) const {
    std::vector<std::int64_t> out(values.size());
    detail::check(MPI_Allreduce(values.data(), out.data(), detail::element_count(values.size()),
                                MPI_INT64_T, MPI_SUM, m_comm),
                  "MPI_Allreduce");
    values.swap(out);
  }
  /// \brief The sum of one integer over the ranks.
  [[nodiscard]] std::int64_t sum(std::int64_t value) const {
    std::vector<std::int64_t> v{value};
    sum_integers(v);
    return v[0];
  }

  /// \brief Every rank's \p value, in rank order, on every rank.
  template <class T>
  [[nodiscard]] std::vector<T> all_gather(const T& value) const {
    static_assert(std::is_trivially_copyable_v<T>);
    std::vector<T> out(static_cast<std::size_t>(m_size));
    const detail::ElementType<T> type;
    detail::check(MPI_Allgather(&value, 1, type.get(), out.data(), 1, type.get(), m_comm),
                  "MPI_Allgather");
    return out;
  }

  /// \brief Every rank's \p values laid one after the other in rank order, on every rank.
  template <class T>
  [[nodiscard]] std::vector<T> all_gather_v(const std::vector<T>& values) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::vector<int> counts = all_gather(detail::element_count(values.size()));
    std::size_t total = 0;
    const std::vector<int> displacements = detail::offsets_of(counts, total);
    std::vector<T> out(total);
    const detail::ElementType<T> type;
    detail::check(
        MPI_Allgatherv(values.data(), counts[static_cast<std::size_t>(m_rank)], type.get(),
                       out.data(), counts.data(), displacements.data(), type.get(), m_comm),
        "MPI_Allgatherv");
    return out;
  }

  /// \brief Every rank's \p values laid one after the other in rank order, on \p root alone
  /// (empty elsewhere).
  template <class T>
  [[nodiscard]] std::vector<T> gather_v(const std::vector<T>& values, int root = 0) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::vector<int> counts = all_gather(detail::element_count(values.size()));
    std::size_t total = 0;
    const std::vector<int> displacements = detail::offsets_of(counts, total);
    std::vector<T> out(m_rank == root ? total : 0);
    const detail::ElementType<T> type;
    detail::check(
        MPI_Gatherv(values.data(), counts[static_cast<std::size_t>(m_rank)], type.get(), out.data(),
                    counts.data(), displacements.data(), type.get(), root, m_comm),
        "MPI_Gatherv");
    return out;
  }

  /// \brief \p values as \p root holds them, on every rank.
  template <class T>
  void broadcast(std::vector<T>& values, int root = 0) const {
    static_assert(std::is_trivially_copyable_v<T>);
    std::uint64_t count = values.size();
    detail::check(MPI_Bcast(&count, 1, MPI_UINT64_T, root, m_comm), "MPI_Bcast");
    values.resize(static_cast<std::size_t>(count));
    const detail::ElementType<T> type;
    detail::check(
        MPI_Bcast(values.data(), detail::element_count(values.size()), type.get(), root, m_comm),
        "MPI_Bcast");
  }

  /// \brief Send \p out[r] to rank r, for every r, and return what each rank sent here, by rank.
  template <class T>
  [[nodiscard]] std::vector<std::vector<T>> all_to_all(
      const std::vector<std::vector<T>>& out) const {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto ranks = static_cast<std::size_t>(m_size);
    std::vector<int> send_counts(ranks), receive_counts(ranks);
    for (std::size_t r = 0; r < ranks; ++r)
      send_counts[r] = detail::element_count(out[r].size());
    detail::check(
        MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, m_comm),
        "MPI_Alltoall");
    std::size_t sent = 0, received = 0;
    const std::vector<int> send_at = detail::offsets_of(send_counts, sent);
    const std::vector<int> receive_at = detail::offsets_of(receive_counts, received);
    std::vector<T> send(sent), receive(received);
    for (std::size_t r = 0; r < ranks; ++r)
      std::copy(out[r].begin(), out[r].end(), send.begin() + send_at[r]);
    const detail::ElementType<T> type;
    detail::check(
        MPI_Alltoallv(send.data(), send_counts.data(), send_at.data(), type.get(), receive.data(),
                      receive_counts.data(), receive_at.data(), type.get(), m_comm),
        "MPI_Alltoallv");
    std::vector<std::vector<T>> in(ranks);
    for (std::size_t r = 0; r < ranks; ++r) {
      const auto from = receive.begin() + receive_at[r];
      in[r].assign(from, from + receive_counts[r]);
    }
    return in;
  }

  /// \brief Send \p out to rank \p to and receive, from rank \p from, what it sends with the
  /// same \p tag (either may be this rank).
  template <class T>
  [[nodiscard]] std::vector<T> send_receive(const std::vector<T>& out, int to, int from,
                                            int tag) const {
    static_assert(std::is_trivially_copyable_v<T>);
    std::uint64_t count = out.size();
    std::uint64_t incoming = 0;
    detail::check(MPI_Sendrecv(&count, 1, MPI_UINT64_T, to, tag, &incoming, 1, MPI_UINT64_T, from,
                               tag, m_comm, MPI_STATUS_IGNORE),
                  "MPI_Sendrecv");
    std::vector<T> in(static_cast<std::size_t>(incoming));
    const detail::ElementType<T> type;
    detail::check(MPI_Sendrecv(out.data(), detail::element_count(out.size()), type.get(), to, tag,
                               in.data(), detail::element_count(in.size()), type.get(), from, tag,
                               m_comm, MPI_STATUS_IGNORE),
                  "MPI_Sendrecv");
    return in;
  }

  /// \brief Wait for every rank.
  void barrier() const { detail::check(MPI_Barrier(m_comm), "MPI_Barrier"); }

 private:
  void swap(Communicator& other) noexcept {
    std::swap(m_comm, other.m_comm);
    std::swap(m_rank, other.m_rank);
    std::swap(m_size, other.m_size);
  }

  MPI_Comm m_comm = MPI_COMM_NULL;
  int m_rank = 0;
  int m_size = 1;
};

/// \brief Run \p body() on rank \p root of \p comm alone (reading or writing a file, say); an
/// exception it throws is thrown again on every rank, as an Error with its message, so that
/// every rank leaves the collective path alike. Collective.
template <class Body>
void on_root(const Communicator& comm, Body&& body, int root = 0) {
  std::vector<char> failure;
  if (comm.rank() == root) {
    try {
      body();
    } catch (const std::exception& e) {
      const std::string what = e.what();
      failure.assign(what.begin(), what.end());
    }
  }
  comm.broadcast(failure, root);
  if (!failure.empty()) throw Error(std::string(failure.begin(), failure.end()));
}

/// \brief Print "bedload: rank R of N: MESSAGE" on standard error and stop every rank of
/// \p comm with exit status \p status (MPI_Abort): a rank that failed must not leave the others
/// waiting in a collective for it.
[[noreturn]] inline void abort_all(MPI_Comm comm, const std::string& message, int status) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  std::fprintf(stderr, "bedload: rank %d of %d: %s\n", rank, size, message.c_str());
  std::fflush(stderr);
  MPI_Abort(comm, status);
  std::abort();  // MPI_Abort does not return
}

/// \brief Run \p body(); if it throws on some rank, that rank reports the error and stops every
/// rank (abort_all) with the exit status \p status_of(exception) gives (2 for a ParameterError,
/// 1 otherwise, by default). Returns what \p body returns.
template <class Body, class StatusOf>
auto run_guarded(MPI_Comm comm, Body&& body, StatusOf&& status_of) -> decltype(body()) {
  try {
    return body();
  } catch (const std::exception& e) {
    abort_all(comm, e.what(), status_of(e));
  }
}

/// \brief run_guarded() with the default statuses.
template <class Body>
auto run_guarded(MPI_Comm comm, Body&& body) -> decltype(body()) {
  return run_guarded(comm, std::forward<Body>(body), [](const std::exception& e) {
    return dynamic_cast<const ParameterError*>(&e) != nullptr ? 2 : 1;
  });
}

}  // namespace bedload::mpi
