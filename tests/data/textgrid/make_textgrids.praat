# Writes the TextGrid fixtures of tests/motion/textgrid_test.cpp with Praat itself, and lists what Praat
# reads back from each. Run from this folder: praat --run make_textgrids.praat
# (Debian: apt-get install praat; these files were written by Praat 6.3.07.)
tg = Create TextGrid: 0, 3.5, "words phones beats", "beats"
Insert boundary: 1, 0.25
Insert boundary: 1, 1.1
Insert boundary: 1, 2.05
Insert boundary: 1, 2.9
Set interval text: 1, 2, "Hello,"
Set interval text: 1, 3, "caf" + "é ""quoted"" word"
Set interval text: 1, 4, "world"
Insert boundary: 2, 0.25
Insert boundary: 2, 0.6
Set interval text: 2, 2, "HH"
Set interval text: 2, 3, "AH0"
Insert point: 3, 1.5, "beat"
Text writing preferences: "UTF-8"
Save as text file: "praat_long_utf8.TextGrid"
Save as short text file: "praat_short_utf8.TextGrid"
Text writing preferences: "UTF-16"
Save as text file: "praat_long_utf16.TextGrid"
Save as short text file: "praat_short_utf16.TextGrid"
# What Praat reads back: tier, start, end, text (one line per interval of the interval tiers).
Text writing preferences: "UTF-8"
deleteFile: "praat_listing.tsv"
Read from file: "praat_long_utf16.TextGrid"
for tier from 1 to 2
  n = Get number of intervals: tier
  for i from 1 to n
    start = Get start time of interval: tier, i
    end = Get end time of interval: tier, i
    text$ = Get label of interval: tier, i
    appendFileLine: "praat_listing.tsv", tier, tab$, fixed$ (start, 6), tab$, fixed$ (end, 6), tab$, text$
  endfor
endfor
