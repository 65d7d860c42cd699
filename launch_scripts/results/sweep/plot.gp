set terminal png size 1100,620 font ',10' noenhanced
set datafile separator '\t'
set datafile missing 'NaN'
set grid
set key outside right
set xtics rotate by -35
set logscale y
set style data linespoints
set xlabel 'cell (settings)'
set offsets 0.3, 0.3, 0, 0
set output 'latency.png'
set title 'paper_sim2 sweep: end to end from the camera sample'
set ylabel 'ms'
plot 'sweep.dat' u 1:3:xtic(2) t 'to actuation p50' pt 7, '' u 1:4 t 'to actuation p90' pt 7, '' u 1:5 t 'to actuation p99' pt 7, '' u 1:6 t 'to actuation max' pt 7, '' u 1:23 t 'to UGV command p50' pt 5, '' u 1:24 t 'to UGV command p99' pt 5
set output 'hops.png'
set title 'paper_sim2 sweep: hop latency (publish -> recorder), p50 filled thick, p99 open thin'
set ylabel 'us'
plot 'sweep.dat' u 1:7:xtic(2) t 'camera p50' lc 1 lw 2 pt 7, '' u 1:8 t 'camera p99' lc 1 lw 1 pt 6, 'sweep.dat' u 1:9 t 'estimates p50' lc 2 lw 2 pt 7, '' u 1:10 t 'estimates p99' lc 2 lw 1 pt 6, 'sweep.dat' u 1:11 t 'uav_cmd p50' lc 3 lw 2 pt 7, '' u 1:12 t 'uav_cmd p99' lc 3 lw 1 pt 6, 'sweep.dat' u 1:13 t 'ugv_cmd p50' lc 4 lw 2 pt 7, '' u 1:14 t 'ugv_cmd p99' lc 4 lw 1 pt 6, 'sweep.dat' u 1:15 t 'ugv_act p50' lc 5 lw 2 pt 7, '' u 1:16 t 'ugv_act p99' lc 5 lw 1 pt 6
set output 'task_error.png'
set title 'paper_sim2 sweep: task error at the end of each run'
set ylabel 'error'
plot 'sweep.dat' u 1:17:xtic(2) t '|e_p| final' pt 7, '' u 1:18 t '|e_s| final (m^2)' pt 7, '' u 1:19 t 'max |e_p| in OA' pt 5, '' u 1:20 t 'max |e_s| in OA (m^2)' pt 5
