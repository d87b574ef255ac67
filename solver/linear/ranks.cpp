#include "solver/linear/ranks.hpp"

#include <petscsys.h>

#include <cstdlib>
#include <list>

#include "solver/linear/petsc_runtime.hpp"

namespace ordinate::linear {
namespace {

bool distributed() { return petsc_running() && rank_count() > 1; }

struct PendingSend {
  std::vector<double> data;
  MPI_Request request;
};
std::list<PendingSend> pending;   // a list: a buffer must not move while its send is in flight
std::vector<MPI_Request> posted;  // receives, by handle; cleared once all are complete
std::size_t completed = 0;

}  // namespace

double max_over_ranks(double value) {
  if (!distributed()) return value;
  double out = value;
  MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  return out;
}

double sum_over_ranks(double value) {
  if (!distributed()) return value;
  double out = value;
  MPI_Allreduce(&value, &out, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  return out;
}

bool any_over_ranks(bool value) {
  if (!distributed()) return value;
  int in = value ? 1 : 0, out = 0;
  MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  return out != 0;
}

void sum_over_ranks(std::vector<double>& values) {
  if (!distributed() || values.empty()) return;
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM,
                PETSC_COMM_WORLD);
}

bool broadcast_from_root(bool value) {
  if (!distributed()) return value;
  int v = value ? 1 : 0;
  MPI_Bcast(&v, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  return v != 0;
}

void send_to(int rank, int tag, const std::vector<double>& values) {
  pending.push_back({values, MPI_REQUEST_NULL});
  PendingSend& s = pending.back();
  MPI_Isend(s.data.data(), static_cast<int>(s.data.size()), MPI_DOUBLE, rank, tag, PETSC_COMM_WORLD,
            &s.request);
}

void receive_from(int rank, int tag, std::vector<double>& values) {
  MPI_Recv(values.data(), static_cast<int>(values.size()), MPI_DOUBLE, rank, tag, PETSC_COMM_WORLD,
           MPI_STATUS_IGNORE);
}

std::size_t post_receive(int rank, int tag, std::vector<double>& values) {
  posted.push_back(MPI_REQUEST_NULL);
  MPI_Irecv(values.data(), static_cast<int>(values.size()), MPI_DOUBLE, rank, tag, PETSC_COMM_WORLD,
            &posted.back());
  return posted.size() - 1;
}

void wait_for_receive(std::size_t handle) {
  MPI_Wait(&posted[handle], MPI_STATUS_IGNORE);
  if (++completed == posted.size()) posted.clear(), completed = 0;
}

void wait_for_sends() {
  for (PendingSend& s : pending) MPI_Wait(&s.request, MPI_STATUS_IGNORE);
  pending.clear();
}

std::vector<double> gather_on_root(const std::vector<double>& local) {
  if (!distributed()) return local;
  const int size = rank_count();
  int count = static_cast<int>(local.size());
  std::vector<int> counts(static_cast<std::size_t>(size)),
      offsets(static_cast<std::size_t>(size), 0);
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, PETSC_COMM_WORLD);
  std::vector<double> all;
  if (rank() == 0) {
    for (int r = 1; r < size; ++r)
      offsets[static_cast<std::size_t>(r)] =
          offsets[static_cast<std::size_t>(r - 1)] + counts[static_cast<std::size_t>(r - 1)];
    all.resize(static_cast<std::size_t>(offsets.back() + counts.back()));
  }
  MPI_Gatherv(local.data(), count, MPI_DOUBLE, all.data(), counts.data(), offsets.data(),
              MPI_DOUBLE, 0, PETSC_COMM_WORLD);
  return all;
}

void abort_all_ranks(int code) {
  if (distributed()) MPI_Abort(PETSC_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace ordinate::linear
