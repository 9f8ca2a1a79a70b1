set terminal svg size 1200,700 enhanced font 'sans,11'
set output "out/bench/bench-rms.svg"
set datafile separator ','
set key outside right top
set grid
set title "Mean RMS force error per family and controller (test seeds; no bar: a run failed, bench.csv counts them)"
set xlabel "family"
set ylabel "RMS error of the measured force during the feed, N"
set termoption noenhanced
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set xtics rotate by -35
set yrange [0:*]
set key inside left top
plot "out/bench/bench-rms.csv" every ::1 using 2:xtic(1) with histograms title "default", \
     "out/bench/bench-rms.csv" every ::1 using 3:xtic(1) with histograms title "learning", \
     "out/bench/bench-rms.csv" every ::1 using 4:xtic(1) with histograms title "dual", \
     "out/bench/bench-rms.csv" every ::1 using 5:xtic(1) with histograms title "fc1", \
     "out/bench/bench-rms.csv" every ::1 using 6:xtic(1) with histograms title "pid_tuned", \
     "out/bench/bench-rms.csv" every ::1 using 7:xtic(1) with histograms title "pid_tuned_family"
