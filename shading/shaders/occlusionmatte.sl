/* occlusionmatte.sl - a matte surface whose ambient light is darkened by
 * ambient occlusion: the fraction of a cosine-weighted hemisphere of rays that
 * hits something within maxdist (cached, book 3.4; "maxerror" 0 traces
 * samples rays from every point).
 */

surface
occlusionmatte(
    float Ka = 1;
    float Kd = 1;
    float samples = 64;
    float maxdist = 1e30;
    float maxerror = -1)
{
    normal Nf = faceforward(normalize(N), I);
    float occ = occlusion(P, Nf, samples, "maxdist", maxdist, "maxerror", maxerror);

    Oi = Os;
    Ci = Os * Cs * (Ka * (1 - occ) * ambient() + Kd * diffuse(Nf));
}
