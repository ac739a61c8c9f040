# A program of your own that links the installed tdvio:
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<tdvio install prefix>
#   cmake --build build-consumer
#   build-consumer/consumer --dataset data/euroc_imu_april --config config/map_board.yaml
cmake_minimum_required(VERSION 3.16)
project(tdvio_consumer LANGUAGES CXX)

find_package(tdvio REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tdvio::tdvio)
